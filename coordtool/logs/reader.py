"""Read a log once into a Recording: commands, joint states, base and end-effector poses."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from coordtool.errors import BadConfigError, BadLogError, MissingTopicError
from coordtool.logs.decoders import (
    BaseSink,
    JointSink,
    JoyScale,
    PoseSink,
    Sink,
    TwistSink,
    skipped_note,
)
from coordtool.logs.jointnames import describe_map, suggest_joint_map
from coordtool.logs.jointtopics import split_joint_topics
from coordtool.logs.mcap_scan import McapScan, open_readable
from coordtool.logs.series import (
    BasePoseSeries,
    JointSeries,
    PoseSeries,
    Recording,
    TimeSource,
    TwistSeries,
)
from coordtool.logs.source import LogSource, open_log
from coordtool.logs.timing import (
    TIME_OPTION,
    TopicTime,
    align_clocks,
    clock_offset_ns,
    decide_time,
)
from coordtool.logs.topics import (
    BASE_TYPES,
    JOINT_STATE,
    ROLE_OPTIONS,
    ROLE_TYPES,
    BaseFrom,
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
    "initial_capacity",
    "lacking_joints",
    "make_sinks",
    "read_joint_states",
    "read_recording",
    "topic_times",
]

# The shipped "msu" robot's joints (coordtool/robots/msu.toml and its URDF).
DEFAULT_ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 8))
DEFAULT_WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")

_MAX_INITIAL_ROWS = 1 << 14  # rows a buffer starts with at most, whatever the index says


_LABELLED = (TIME_OPTION, "base_from")  # the fields option_labels may name


@dataclass(frozen=True, slots=True)
class ReadOptions:
    """How to read a log.

    Attributes:
        arm_joint_names: the robot's arm joints, in its order; matched by name in messages.
        wheel_joint_names: the left and right wheel joints; optional in the log.
        twist_topic: spaceball topic to use instead of the automatic choice.
        joints_topic: JointState topic to use instead of the automatic choice.
        wheels_topic: JointState topic of the wheels, when not the joints topic.
        odom_topic: Odometry (or /tf) topic to use instead of the automatic choice.
        ee_pose_topic: PoseStamped topic of the measured end-effector pose.
        time_source: HEADER decides per topic (header stamps unless all zero); LOG forces
            log times.
        joy_scale: scale of spacenav Joy axes to a twist.
        base_frame: child frame of the base in /tf, used when there is no odometry.
        joint_map: (log name, URDF name) pairs for a log whose joints are named otherwise.
        base_from: odometry, /tf or the wheel joints; AUTO takes the first the log has.
        labels: (role, text) pairs: how messages name what chooses a role's topic, where
            not by its field (ROLE_OPTIONS), e.g. the command line's flags.
        option_labels: (field, text) pairs: the same for the fields ``time_source`` and
            ``base_from`` (e.g. ``("time_source", "--time")``); named by the field if absent.
    """

    arm_joint_names: tuple[str, ...] = DEFAULT_ARM_JOINTS
    wheel_joint_names: tuple[str, ...] = DEFAULT_WHEEL_JOINTS
    twist_topic: str | None = None
    joints_topic: str | None = None
    wheels_topic: str | None = None
    odom_topic: str | None = None
    ee_pose_topic: str | None = None
    time_source: TimeSource = TimeSource.HEADER
    joy_scale: JoyScale = field(default_factory=JoyScale)
    base_frame: str = "base_link"
    joint_map: tuple[tuple[str, str], ...] = ()
    base_from: BaseFrom = BaseFrom.AUTO
    labels: tuple[tuple[Role, str], ...] = ()
    option_labels: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        for name, _ in self.option_labels:
            if name not in _LABELLED:
                raise BadConfigError(
                    f"option_labels: {name!r}; expected one of {', '.join(_LABELLED)}"
                )
        known = (*self.arm_joint_names, *self.wheel_joint_names)
        taken: dict[str, str] = {}
        for log_name, urdf_name in self.joint_map:
            if urdf_name not in known:
                raise BadConfigError(
                    f"joint map {log_name}={urdf_name}: {urdf_name} is no joint of the robot; "
                    f"its joints are {', '.join(known)}"
                )
            if urdf_name in taken and taken[urdf_name] != log_name:
                raise BadConfigError(
                    f"joint map {log_name}={urdf_name}: {taken[urdf_name]} is mapped to "
                    f"{urdf_name} already"
                )
            taken[urdf_name] = log_name

    @property
    def renames(self) -> dict[str, str]:
        """{log name: URDF name} of the joint map."""
        return dict(self.joint_map)

    @classmethod
    def for_robot(cls, robot: MobileManipulator, **overrides: object) -> ReadOptions:
        """Options naming a robot's arm and wheel joints; keyword overrides for the rest.

        A ``joint_map`` override (the command line's) extends and overrides the robot
        TOML's [joint_map].
        """
        joint_map = dict(robot.config.joint_map)
        joint_map.update(dict(overrides.pop("joint_map", ())))  # type: ignore[call-overload]
        return cls(
            arm_joint_names=tuple(robot.joint_names),
            wheel_joint_names=tuple(robot.wheel_joint_names),
            joint_map=tuple(joint_map.items()),
            **overrides,  # type: ignore[arg-type]
        )

    def option_label(self, name: str) -> str:
        """How messages name the field ``name`` (time_source, base_from): its label or itself."""
        return dict(self.option_labels).get(name, name)

    def label(self, role: Role) -> str:
        """How messages name what chooses the topic of a role (labels, else its field)."""
        return dict(self.labels).get(role, ROLE_OPTIONS[role])

    def override(self, role: Role) -> str | None:
        """The user's topic for a role, if any."""
        return {
            Role.COMMANDS: self.twist_topic,
            Role.JOINTS: self.joints_topic,
            Role.WHEELS: self.wheels_topic,
            Role.BASE: self.odom_topic,
            Role.EE_POSE: self.ee_pose_topic,
        }[role]


def initial_capacity(count: int) -> int:
    """A buffer's first size from an index's message count: a hint, never trusted.

    A damaged or hostile index may claim 10^12 messages; buffers start at most this big
    and grow as messages really arrive (RowBuffer doubles).
    """
    return min(max(int(count), 0) + 1, _MAX_INITIAL_ROWS)


def choose_topics(log: LogSource, options: ReadOptions) -> dict[Role, TopicChoice]:
    """The topic choice of every role (ambiguous or empty choices included)."""
    types = {Role.BASE: BASE_TYPES[options.base_from]}
    choices = {
        role: select_topic(
            role, log.topics, options.override(role), types.get(role), options.label(role)
        )
        for role in Role
    }
    labels = {role: options.label(role) for role in Role}
    return split_joint_topics(
        log, choices, options.arm_joint_names, options.wheel_joint_names, options.renames, labels
    )


def _no_commands(source: Path, choice: TopicChoice, label: str) -> MissingTopicError:
    if choice.ambiguous:
        return MissingTopicError(f"{source}: commands: {choice.reason}")
    types = ", ".join(ROLE_TYPES[Role.COMMANDS])
    return MissingTopicError(
        f"{source}: no spaceball topic (no {types}); expected the operator's commands, "
        f"usually on /spacenav/twist (choose another with {label})"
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
        topic, msgtype, cap = choice.topic, choice.msgtype, initial_capacity(counts[choice.topic])
        src = log.path
        if role is Role.COMMANDS:
            sinks[role] = TwistSink(
                src,
                topic,
                msgtype=msgtype,
                joy_scale=options.joy_scale,
                capacity=cap,
            )
        elif role in (Role.JOINTS, Role.WHEELS):
            if role is Role.WHEELS and topic == choices[Role.JOINTS].topic:
                continue  # the joints topic collects the wheels too
            sinks[role] = JointSink(
                src,
                topic,
                arm_names=options.arm_joint_names if role is Role.JOINTS else (),
                wheel_names=options.wheel_joint_names,
                renames=options.renames,
                capacity=cap,
                cdr=log.is_cdr,
                deserialize=log.deserializer(msgtype),
            )
        elif role is Role.BASE:
            sinks[role] = BaseSink(
                src,
                topic,
                msgtype=msgtype,
                base_frame=options.base_frame,
                capacity=cap,
            )
        else:
            sinks[role] = PoseSink(src, topic, cap)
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


def topic_times(
    sinks: dict[Role, Sink], source: TimeSource, label: str = TIME_OPTION
) -> dict[Role, TopicTime]:
    """The time rule of every sink's topic, on one clock (see coordtool.logs.timing).

    ``label`` is what chooses the time source, as messages name it.
    """
    times = {
        sink.topic: decide_time(sink.topic, sink.stamps(), sink.stamped, source, label)
        for sink in sinks.values()
    }
    # topics without samples have no clock to align
    offsets = {}
    for sink in sinks.values():
        stamps, logs = np.concatenate(sink.stamps()), np.concatenate(sink.log_times())
        if stamps.size:
            offsets[sink.topic] = clock_offset_ns(stamps, logs)
    aligned = align_clocks({t: times[t] for t in offsets}, offsets)
    return {role: aligned.get(sink.topic, times[sink.topic]) for role, sink in sinks.items()}


def _decoding(
    deserialize: Callable[[bytes | memoryview], object], push: Callable[[object, int], None]
) -> Callable[[bytes | memoryview, int], None]:
    def handle(raw: bytes | memoryview, log_ns: int) -> None:
        push(deserialize(raw), log_ns)

    return handle


def _joint_notes(
    sink: JointSink, options: ReadOptions, wheels: bool, arm: bool = True
) -> list[str]:
    notes = [
        n
        for n in (skipped_note(sink, 0) if arm else None, skipped_note(sink, 1) if wheels else None)
        if n is not None
    ]
    if arm and not len(sink.arm):
        notes.append(f"arm joints: {lacking_joints(sink, options.arm_joint_names, options)}")
    if wheels and options.wheel_joint_names and not len(sink.wheels):
        notes.append(f"wheel joints: {lacking_joints(sink, options.wheel_joint_names, options)}")
    return notes


def lacking_joints(sink: JointSink, wanted: tuple[str, ...], options: ReadOptions) -> str:
    """What a JointState topic lacks of the wanted joints, what it names, and a map to try."""
    renames = options.renames
    back = {v: k for k, v in renames.items()}
    seen = tuple(sink.seen_names)
    names = [f"{back[w]} (mapped to {w})" if w in back else w for w in wanted]
    absent = [n for n, w in zip(names, wanted, strict=True) if back.get(w, w) not in seen]
    text = (
        f"{sink.topic} never names {', '.join(absent or names)} together; "
        f"it names {', '.join(seen) or 'no joints'}"
    )
    robot = (*options.arm_joint_names, *options.wheel_joint_names)
    found = suggest_joint_map([w for w in robot if w not in back], seen)
    if found:
        text += f"; they look renamed, try {describe_map(found)} (or a [joint_map] table)"
    return text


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
    path = Path(path)
    opened = open_readable(path)
    if isinstance(opened, McapScan):
        raise BadLogError(f"{path}: cannot replay it: {'; '.join(opened.lacking)}")
    with opened as log:
        if log.message_count == 0:
            raise BadLogError(f"{log.path}: the log holds no messages; expected a recording")
        choices = choose_topics(log, options)
        if choices[Role.COMMANDS].topic is None:
            raise _no_commands(log.path, choices[Role.COMMANDS], options.label(Role.COMMANDS))
        for role in (Role.JOINTS, Role.WHEELS, Role.BASE):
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
        time_source: HEADER decides per topic (header stamps unless all zero); LOG forces
            log times.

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
            arm_names=joint_names,
            wheel_names=(),
            capacity=initial_capacity(count),
            cdr=log.is_cdr,
            deserialize=log.deserializer(JOINT_STATE),
        )
        log.feed(handlers(log, {Role.JOINTS: sink}))
        arrays = sink.arrays("arm", topic_times({Role.JOINTS: sink}, time_source)[Role.JOINTS])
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
    times = topic_times(sinks, options.time_source, options.option_label(TIME_OPTION))
    notes += [t.note for t in times.values()]
    cmd_t, cmd_twist = cmd.arrays(times[Role.COMMANDS])
    timed: list[np.ndarray] = [cmd_t]
    arm = wheels = base = pose = None
    joints = sinks.get(Role.JOINTS)
    wheel_sink = sinks.get(Role.WHEELS, joints)
    if isinstance(joints, JointSink):
        arm = joints.arrays("arm", times[Role.JOINTS])
        notes += _joint_notes(joints, options, wheel_sink is joints)
    if isinstance(wheel_sink, JointSink):
        role = Role.WHEELS if Role.WHEELS in sinks else Role.JOINTS
        wheels = wheel_sink.arrays("wheels", times[role])
        if wheel_sink is not joints:
            notes += _joint_notes(wheel_sink, options, True, arm=False)
    if isinstance(joints, JointSink) or isinstance(wheel_sink, JointSink):
        timed += [a[0] for a in (arm, wheels) if a is not None]
    base_sink = sinks.get(Role.BASE)
    if isinstance(base_sink, BaseSink):
        if len(base_sink):
            base = base_sink.arrays(times[Role.BASE])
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
        try:
            pose = pose_sink.arrays(times[Role.EE_POSE])
        except BadLogError as err:  # optional: set aside with the reason, not fatal
            notes.append(f"end-effector pose (optional) not used: {err}")
        else:
            timed.append(pose[0])
    t0 = int(min(int(t[0]) for t in timed if t.size))

    def rel(t_ns: np.ndarray) -> np.ndarray:
        return (t_ns - t0).astype(np.float64) / 1e9

    def joint_series(a: tuple | None, sink: Sink | None) -> JointSeries | None:
        if a is None or not isinstance(sink, JointSink):
            return None
        return JointSeries(sink.topic, rel(a[0]), a[1], a[2].copy(), a[3].copy())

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
        arm=joint_series(arm, joints),
        wheels=joint_series(wheels, wheel_sink),
        base=base_series,
        ee_pose=pose_series,
        notes=tuple(notes),
    )
