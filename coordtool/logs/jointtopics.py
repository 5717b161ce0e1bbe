"""Arm and wheel joints on one JointState topic or on two (an arm and a base controller's)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from coordtool.logs.source import LogSource
from coordtool.logs.topics import JOINT_STATE, ROLE_OPTIONS, Role, TopicChoice

__all__ = ["split_joint_topics"]


def _names(log: LogSource, topic: str, renames: Mapping[str, str]) -> set[str]:
    """The (renamed) joint names of a topic's first message."""
    msg = log.first_message(topic)
    names = getattr(msg, "name", None) or ()
    return {renames.get(n, n) for n in names}


def split_joint_topics(
    log: LogSource,
    choices: dict[Role, TopicChoice],
    arm: Sequence[str],
    wheels: Sequence[str],
    renames: Mapping[str, str],
    labels: Mapping[Role, str] = ROLE_OPTIONS,
) -> dict[Role, TopicChoice]:
    """Choose the arm's and the wheels' JointState topics by the names they carry.

    With several JointState topics, the topic whose first message names every arm joint
    holds the arm (unless the joints topic was chosen); when it lacks the wheels, a topic
    naming both wheels holds them (Role.WHEELS, unless the wheels topic was chosen). Two
    topics naming all the arm joints (or both wheels) are ambiguous unless one is the
    usual choice.

    Args:
        log: the open log (first messages are read).
        choices: the choice of every role; JOINTS and WHEELS are replaced.
        arm, wheels: the robot's arm and wheel joints (URDF names).
        renames: the joint map, log name -> URDF name.
        labels: what chooses each role's topic, as messages name it.
    """
    out = dict(choices)
    joints = choices[Role.JOINTS]
    none = TopicChoice(Role.WHEELS, None, None, (), "the wheels are on the joints topic")
    wheels_chosen = choices[Role.WHEELS].reason.startswith("chosen with")
    out[Role.WHEELS] = choices[Role.WHEELS] if wheels_chosen else none
    cands = [t.name for t in log.topics if t.msgtype == JOINT_STATE and t.count > 0]
    if len(cands) < 2:
        return out
    chosen = {Role.JOINTS: joints.reason.startswith("chosen with"), Role.WHEELS: wheels_chosen}
    named = {t: _names(log, t, renames) for t in cands}
    for role, wanted in ((Role.JOINTS, arm), (Role.WHEELS, wheels)):
        if not wanted or chosen[role]:
            continue
        fit = sorted(t for t in cands if set(wanted) <= named[t])
        usual = joints.topic if joints.topic in fit else None
        if role is Role.WHEELS and out[Role.JOINTS].topic in fit:
            continue  # on the arm's topic: the usual case
        if len(fit) == 1 or usual:
            topic = usual or fit[0]
            others = ", ".join(t for t in cands if t != topic)
            reason = f"its messages name the {role.value}; also JointState: {others}"
            out[role] = TopicChoice(role, topic, JOINT_STATE, tuple(cands), reason)
        elif len(fit) > 1:
            reason = (
                f"several topics name all the {role.value}: {', '.join(fit)}; "
                f"choose one with {labels[role]}"
            )
            out[role] = TopicChoice(role, None, None, tuple(fit), reason)
    return out
