"""Which topic of a log holds commands, joints, base pose and end-effector pose."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

from coordtool.core.control.names import PERCEPTIVE, TRADITIONAL
from coordtool.errors import MissingTopicError
from coordtool.logs.run_topics import TF_STATIC_TOPIC, controller_topic

if TYPE_CHECKING:  # logs.source imports rosbags' readers, which choosing flags need not
    from coordtool.logs.source import TopicInfo

__all__ = [
    "BASE_TYPES",
    "ROLE_OPTIONS",
    "ROLE_TYPES",
    "BaseFrom",
    "Role",
    "TopicChoice",
    "select_topic",
]

TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
JOY = "sensor_msgs/msg/Joy"
JOINT_STATE = "sensor_msgs/msg/JointState"
ODOMETRY = "nav_msgs/msg/Odometry"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF2 = "tf2_msgs/msg/TFMessage"
TF1 = "tf/msg/tfMessage"


class Role(StrEnum):
    """What coordtool takes from a topic."""

    COMMANDS = "commands"
    JOINTS = "joints"
    WHEELS = "wheel joints"  # only when the wheels come on a topic of their own
    BASE = "base pose"
    EE_POSE = "end-effector pose"


# Types that can fill each role, best first: a Twist topic beats a Joy topic, odometry
# beats /tf.
ROLE_TYPES: dict[Role, tuple[str, ...]] = {
    Role.COMMANDS: (TWIST, TWIST_STAMPED, JOY),
    Role.JOINTS: (JOINT_STATE,),
    Role.WHEELS: (JOINT_STATE,),
    Role.BASE: (ODOMETRY, TF2, TF1),
    Role.EE_POSE: (POSE_STAMPED,),
}


class BaseFrom(StrEnum):
    """Where the base pose comes from (``--base-from``)."""

    AUTO = "auto"  # odometry, else /tf, else the wheel joints
    ODOM = "odom"
    TF = "tf"
    WHEELS = "wheels"  # integrated from the wheel joints through the base model


# The base topic types each choice reads (none for the wheels: they are joint states).
BASE_TYPES: dict[BaseFrom, tuple[str, ...]] = {
    BaseFrom.AUTO: ROLE_TYPES[Role.BASE],
    BaseFrom.ODOM: (ODOMETRY,),
    BaseFrom.TF: (TF2, TF1),
    BaseFrom.WHEELS: (),
}

# The ReadOptions field that chooses the topic of a role: how messages name that choice
# unless the caller names it otherwise (the CLI names its flags, app/options.py).
ROLE_OPTIONS: dict[Role, str] = {
    Role.COMMANDS: "twist_topic",
    Role.JOINTS: "joints_topic",
    Role.WHEELS: "wheels_topic",
    Role.BASE: "odom_topic",
    Role.EE_POSE: "ee_pose_topic",
}

# Usual names, most usual first. coordtool's own logs hold one namespace per controller;
# the perceptive one is preferred (both start from the same state).
_OWN = (PERCEPTIVE, TRADITIONAL)
_USUAL_NAMES: dict[Role, tuple[str, ...]] = {
    Role.COMMANDS: (
        "/spacenav/twist",
        "/spacenav/joy",
        "/spacemouse/twist",
        "/spacemouse/joy",
        "/servo_node/delta_twist_cmds",  # the operator's twist sent on to MoveIt Servo
    ),
    Role.JOINTS: ("/joint_states", *(controller_topic(c, "joint_states") for c in _OWN)),
    Role.WHEELS: (),
    Role.BASE: ("/odom", *(controller_topic(c, "odom") for c in _OWN), "/tf"),
    Role.EE_POSE: ("/ee_pose", *(controller_topic(c, "ee_pose") for c in _OWN)),
}

# Last path element of usual names, for namespaced topics such as /robot/joint_states.
_USUAL_LEAVES: dict[Role, tuple[str, ...]] = {
    Role.COMMANDS: ("twist", "joy", "delta_twist_cmds"),
    Role.JOINTS: ("joint_states",),
    Role.WHEELS: ("joint_states",),
    Role.BASE: ("odom", "odometry", "tf"),
    Role.EE_POSE: ("ee_pose", "tool_pose", "tcp_pose"),
}


@dataclass(frozen=True, slots=True)
class TopicChoice:
    """The outcome of choosing a topic for one role.

    Attributes:
        role: what the topic is for.
        topic: the chosen topic, or None when none fits or several fit equally.
        msgtype: its message type, or None.
        candidates: every topic of a fitting type, sorted by name.
        reason: one phrase saying why the topic was chosen, or why none was.
    """

    role: Role
    topic: str | None
    msgtype: str | None
    candidates: tuple[str, ...]
    reason: str

    @property
    def ambiguous(self) -> bool:
        """Several topics fit and none is more usual than the others."""
        return self.topic is None and len(self.candidates) > 1

    def require(self, source: Path) -> str:
        """The chosen topic.

        Args:
            source: the log, named in the error.

        Raises:
            MissingTopicError: no topic fits, or several fit equally.
        """
        if self.topic is None:
            raise MissingTopicError(f"{source}: {self.role.value}: {self.reason}")
        return self.topic

    @property
    def note(self) -> str:
        """One line for the user: the role, the topic and why."""
        return f"{self.role.value}: {self.topic or 'none'} ({self.reason})"


def _rank(role: Role, topic: TopicInfo) -> tuple[int, int]:
    """Sort key: how usual the name is (0 best; len(names) for a usual leaf), then the type."""
    names = _USUAL_NAMES[role]
    if topic.name in names:
        name_rank = names.index(topic.name)
    elif topic.name.rsplit("/", 1)[-1] in _USUAL_LEAVES[role]:
        name_rank = len(names)
    else:
        name_rank = len(names) + 1
    return name_rank, ROLE_TYPES[role].index(topic.msgtype)


def _fitting(role: Role, topics: Sequence[TopicInfo], types: tuple[str, ...]) -> list[TopicInfo]:
    """Topics whose type fits the role; for the base, odometry hides /tf when present."""
    # Desired poses and static transforms never hold a measured state.
    fitting = [
        t
        for t in topics
        if t.msgtype in types and "desired" not in t.name and t.name != TF_STATIC_TOPIC
    ]
    if role is Role.BASE and any(t.msgtype == ODOMETRY for t in fitting):
        fitting = [t for t in fitting if t.msgtype == ODOMETRY]
    return fitting


def select_topic(
    role: Role,
    topics: Sequence[TopicInfo],
    override: str | None = None,
    types: tuple[str, ...] | None = None,
    label: str | None = None,
) -> TopicChoice:
    """Choose the topic for a role by message type and usual names.

    Args:
        role: what the topic is for.
        topics: every topic of the log.
        override: a topic the user chose; it must exist and have a fitting type.
        types: the fitting types, a subset of ROLE_TYPES[role] (all of them when None).
        label: what chooses the topic, as messages name it (ROLE_OPTIONS[role] if None).

    Raises:
        MissingTopicError: the override does not exist or has the wrong type.
    """
    types = ROLE_TYPES[role] if types is None else types
    flag = ROLE_OPTIONS[role] if label is None else label
    wanted = ", ".join(types)
    if override is not None:
        found = next((t for t in topics if t.name == override), None)
        if found is None:
            listed = ", ".join(sorted(t.name for t in topics if t.msgtype in types)) or "none"
            raise MissingTopicError(
                f"{flag} {override}: no such topic; topics of type {wanted}: {listed}"
            )
        if found.msgtype not in types:
            raise MissingTopicError(
                f"{flag} {override}: has type {found.msgtype}; expected one of {wanted}"
            )
        return TopicChoice(role, found.name, found.msgtype, (found.name,), f"chosen with {flag}")
    if not types:
        return TopicChoice(role, None, None, (), "not read (--base-from wheels)")
    fitting = _fitting(role, topics, types)
    names = tuple(sorted(t.name for t in fitting))
    # Topics without messages are candidates only when nothing else is.
    live = [t for t in fitting if t.count > 0] or fitting
    if not live:
        return TopicChoice(role, None, None, (), f"no topic of type {wanted}")
    if len(live) == 1:
        only = live[0]
        return TopicChoice(role, only.name, only.msgtype, names, f"the only {only.msgtype} topic")
    ranked = sorted(live, key=lambda t: _rank(role, t))
    best = _rank(role, ranked[0])
    unusual = best[0] > len(_USUAL_NAMES[role])
    if unusual or best == _rank(role, ranked[1]):
        tied = ", ".join(sorted(t.name for t in ranked if _rank(role, t) == best))
        return TopicChoice(
            role,
            None,
            None,
            names,
            f"several topics fit for the {role.value}: {tied}; choose one with {flag}",
        )
    others = ", ".join(n for n in names if n != ranked[0].name)
    return TopicChoice(
        role,
        ranked[0].name,
        ranked[0].msgtype,
        names,
        f"the most usual name; also fitting: {others}",
    )
