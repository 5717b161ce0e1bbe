"""Read a log once into a Recording: commands, joint states, base and end-effector poses."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from coordtool.errors import BadLogError, MissingTopicError
from coordtool.logs.decoders import BaseSink, JointSink, JoyScale, PoseSink, Sink, TwistSink
from coordtool.logs.series import (
    BasePoseSeries,
    JointSeries,
    PoseSeries,
    Recording,
    TimeSource,
    TwistSeries,
)
from coordtool.logs.source import LogSource, TopicInfo, open_log
from coordtool.logs.topics import (
    JOINT_STATE,
    ROLE_FLAGS,
    ROLE_TYPES,
    Role,
    TopicChoice,
    select_topic,
)

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator

__all__ = [
    "DEFAULT_ARM_JOINTS",
    "DEFAULT_WHEEL_JOINTS",
    "ReadOptions",
    "choose_topics",
    "handlers",
    "make_sinks",
    "read_joint_states",
    "read_recording",
]

# The shipped "msu" robot's joints (coordtool/robots/msu.toml and its URDF).
DEFAULT_ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 8))
DEFAULT_WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")


@dataclass(frozen=True, slots=True)
class ReadOptions:
    """How to read a log.

    Attributes:
        arm_joint_names: the robot's arm joints, in its order; matched by name in messages.
        wheel_joint_names: the left and right wheel joints; optional in the log.
        twist_topic: spaceball topic to use instead of the automatic choice.
        joints_topic: JointState topic to use instead of the automatic choice.
        odom_topic: Odometry (or /tf) topic to use instead of the automatic choice.
        ee_pose_topic: PoseStamped topic of the measured end-effector pose.
        time_source: header stamps (when non-zero) or log times.
        joy_scale: scale of spacenav Joy axes to a twist.
        base_frame: child frame of the base in /tf, used when there is no odometry.
    """

    arm_joint_names: tuple[str, ...] = DEFAULT_ARM_JOINTS
    wheel_joint_names: tuple[str, ...] = DEFAULT_WHEEL_JOINTS
    twist_topic: str | None = None
    joints_topic: str | None = None
    odom_topic: str | None = None
    ee_pose_topic: str | None = None
    time_source: TimeSource = TimeSource.HEADER
    joy_scale: JoyScale = field(default_factory=JoyScale)
    base_frame: str = "base_link"

    @classmethod
    def for_robot(cls, robot: MobileManipulator, **overrides: object) -> ReadOptions:
        """Options naming a robot's arm and wheel joints; keyword overrides for the rest."""
        return cls(
            arm_joint_names=tuple(robot.joint_names),
            wheel_joint_names=tuple(robot.wheel_joint_names),
            **overrides,  # type: ignore[arg-type]
        )

    def override(self, role: Role) -> str | None:
        """The user's topic for a role, if any."""
        return {
            Role.COMMANDS: self.twist_topic,
            Role.JOINTS: self.joints_topic,
            Role.BASE: self.odom_topic,
            Role.EE_POSE: self.ee_pose_topic,
        }[role]


def choose_topics(topics: tuple[TopicInfo, ...], options: ReadOptions) -> dict[Role, TopicChoice]:
    """The topic choice of every role (ambiguous or empty choices included)."""
    return {role: select_topic(role, topics, options.override(role)) for role in Role}


def _no_commands(source: Path, choice: TopicChoice) -> MissingTopicError:
    if choice.ambiguous:
        return MissingTopicError(f"{source}: commands: {choice.reason}")
    types = ", ".join(ROLE_TYPES[Role.COMMANDS])
    return MissingTopicError(
        f"{source}: no spaceball topic (no {types}); expected the operator's commands, "
        f"usually on /spacenav/twist (choose another with {ROLE_FLAGS[Role.COMMANDS]})"
    )


def make_sinks(
    log: LogSource, choices: dict[Role, TopicChoice], options: ReadOptions
) -> dict[Role, Sink]:
    """One sink per role whose topic is chosen, sized by the topic's message count."""
    counts = {t.name: t.count for t in log.topics}
    sinks: dict[Role, Sink] = {}
    for role, choice in choices.items():
        if choice.topic is None or choice.msgtype is None:
            continue
        topic, msgtype, cap = choice.topic, choice.msgtype, counts[choice.topic] + 1
        src, ts = log.path, options.time_source
        if role is Role.COMMANDS:
            sinks[role] = TwistSink(
                src,
                topic,
                msgtype=msgtype,
                time_source=ts,
                joy_scale=options.joy_scale,
                capacity=cap,
            )
        elif role is Role.JOINTS:
            sinks[role] = JointSink(
                src,
                topic,
                time_source=ts,
                arm_names=options.arm_joint_names,
                wheel_names=options.wheel_joint_names,
                capacity=cap,
                cdr=log.is_cdr,
                deserialize=log.deserializer(msgtype),
            )
        elif role is Role.BASE:
            sinks[role] = BaseSink(
                src,
                topic,
                msgtype=msgtype,
                time_source=ts,
                base_frame=options.base_frame,
                capacity=cap,
            )
        else:
            sinks[role] = PoseSink(src, topic, ts, cap)
    return sinks


def handlers(
    log: LogSource, sinks: dict[Role, Sink]
) -> dict[str, Callable[[bytes | memoryview, int], None]]:
    """topic -> handler(raw, log time) feeding each sink; JointState skips deserializing."""
    out: dict[str, Callable[[bytes | memoryview, int], None]] = {}
    msgtypes = {t.name: t.msgtype for t in log.topics}
    for sink in sinks.values():
        if isinstance(sink, JointSink):
            out[sink.topic] = sink.push_raw
        else:
            out[sink.topic] = _decoding(log.deserializer(msgtypes[sink.topic]), sink.push)
    return out


def _decoding(
    deserialize: Callable[[bytes | memoryview], object], push: Callable[[object, int], None]
) -> Callable[[bytes | memoryview, int], None]:
    def handle(raw: bytes | memoryview, log_ns: int) -> None:
        push(deserialize(raw), log_ns)

    return handle


def _joint_notes(sink: JointSink, options: ReadOptions) -> list[str]:
    notes = []
    seen = ", ".join(sink.first_names or ()) or "no joints"
    if not len(sink.arm):
        notes.append(
            f"arm joints: no message on {sink.topic} names all of "
            f"{', '.join(options.arm_joint_names)}; it names {seen}"
        )
    if options.wheel_joint_names and not len(sink.wheels):
        notes.append(
            f"wheel joints: no message on {sink.topic} names {', '.join(options.wheel_joint_names)}"
        )
    return notes


def read_recording(path: str | Path, options: ReadOptions | None = None) -> Recording:
    """Read a log once into typed arrays.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder.
        options: joint names, topic overrides, time source; defaults fit the "msu" robot.

    Raises:
        BadLogError: the log is damaged, empty or holds invalid values.
        MissingTopicError: there is no spaceball topic, or a role's topic is ambiguous.
    """
    options = options or ReadOptions()
    with open_log(path) as log:
        if log.message_count == 0:
            raise BadLogError(f"{log.path}: the log holds no messages; expected a recording")
        choices = choose_topics(log.topics, options)
        if choices[Role.COMMANDS].topic is None:
            raise _no_commands(log.path, choices[Role.COMMANDS])
        for role in (Role.JOINTS, Role.BASE):
            if choices[role].ambiguous:
                choices[role].require(log.path)
        notes = [c.note for c in choices.values()]
        if choices[Role.EE_POSE].ambiguous:
            choices.pop(Role.EE_POSE)
        sinks = make_sinks(log, choices, options)
        log.feed(handlers(log, sinks))
        return _assemble(log, sinks, options, notes)


def read_joint_states(
    path: str | Path,
    joint_names: tuple[str, ...],
    topic: str | None = None,
    time_source: TimeSource = TimeSource.HEADER,
) -> JointSeries:
    """Read only the states of the named joints from one JointState topic.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder.
        joint_names: (n,) joints to keep, in this order; matched by name in each message.
        topic: JointState topic; chosen by usual names when None.
        time_source: header stamps (when non-zero) or log times.

    Returns:
        The series, with t_s counted from its first sample.

    Raises:
        BadLogError: the log is damaged or no message names all the joints.
        MissingTopicError: there is no JointState topic, or several fit.
    """
    with open_log(path) as log:
        choice = select_topic(Role.JOINTS, log.topics, topic)
        name = choice.require(log.path)
        count = next(t.count for t in log.topics if t.name == name)
        sink = JointSink(
            log.path,
            name,
            time_source=time_source,
            arm_names=joint_names,
            wheel_names=(),
            capacity=count + 1,
            cdr=log.is_cdr,
            deserialize=log.deserializer(JOINT_STATE),
        )
        log.feed(handlers(log, {Role.JOINTS: sink}))
        arrays = sink.arrays("arm")
        if arrays is None:
            seen = ", ".join(sink.first_names or ()) or "no joints"
            raise BadLogError(
                f"{log.path}: {name}: no message names all of {', '.join(joint_names)}; "
                f"it names {seen}"
            )
        t_ns, names, q, qd = arrays
        return JointSeries(name, (t_ns - t_ns[0]) / 1e9, names, q.copy(), qd.copy())


def _assemble(
    log: LogSource, sinks: dict[Role, Sink], options: ReadOptions, notes: list[str]
) -> Recording:
    """Validate every sink and turn its buffers into series on one time base."""
    cmd = sinks[Role.COMMANDS]
    assert isinstance(cmd, TwistSink)
    if not len(cmd):
        raise MissingTopicError(
            f"{log.path}: {cmd.topic}: the spaceball topic holds no messages; "
            "expected the operator's commands"
        )
    cmd_t, cmd_twist = cmd.arrays()
    timed: list[np.ndarray] = [cmd_t]
    arm = wheels = base = pose = None
    joints = sinks.get(Role.JOINTS)
    if isinstance(joints, JointSink):
        arm, wheels = joints.arrays("arm"), joints.arrays("wheels")
        notes += _joint_notes(joints, options)
        timed += [a[0] for a in (arm, wheels) if a is not None]
    base_sink = sinks.get(Role.BASE)
    if isinstance(base_sink, BaseSink):
        if len(base_sink):
            base = base_sink.arrays()
            timed.append(base[0])
            if base_sink.frame_id and base_sink.child_frame_id:
                notes.append(
                    f"base pose: {base_sink.child_frame_id} in {base_sink.frame_id} "
                    f"from {base_sink.topic}"
                )
        else:
            frames = ", ".join(sorted(base_sink.child_frames)) or "none"
            notes.append(
                f"base pose: no transform to {options.base_frame} on {base_sink.topic}; "
                f"child frames there: {frames}"
            )
    pose_sink = sinks.get(Role.EE_POSE)
    if isinstance(pose_sink, PoseSink) and len(pose_sink):
        pose = pose_sink.arrays()
        timed.append(pose[0])
    t0 = int(min(int(t[0]) for t in timed if t.size))

    def rel(t_ns: np.ndarray) -> np.ndarray:
        return (t_ns - t0).astype(np.float64) / 1e9

    def joint_series(a: tuple | None) -> JointSeries | None:
        if a is None or not isinstance(joints, JointSink):
            return None
        return JointSeries(joints.topic, rel(a[0]), a[1], a[2].copy(), a[3].copy())

    base_series = None
    if base is not None and isinstance(base_sink, BaseSink):
        b = base[1]
        base_series = BasePoseSeries(
            base_sink.topic,
            base_sink.frame_id,
            base_sink.child_frame_id,
            rel(base[0]),
            b[:, 0].copy(),
            b[:, 1].copy(),
            b[:, 2].copy(),
            b[:, 3].copy(),
            b[:, 4].copy(),
        )
    pose_series = None
    if pose is not None and isinstance(pose_sink, PoseSink):
        pose_series = PoseSeries(pose_sink.topic, pose_sink.frame_id, rel(pose[0]), pose[1].copy())
    return Recording(
        path=log.path,
        format=log.format,
        t0_ns=t0,
        commands=TwistSeries(cmd.topic, cmd.frame_id, rel(cmd_t), cmd_twist.copy()),
        arm=joint_series(arm),
        wheels=joint_series(wheels),
        base=base_series,
        ee_pose=pose_series,
        notes=tuple(notes),
    )
