"""Read a log once into a Recording: commands, joint states, base and end-effector poses.

The topics are chosen here and the sinks fed (coordtool.logs.decoders, joint_sink); the
sinks become a Recording in coordtool.logs.assemble; the options are coordtool.logs.options.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from coordtool.errors import BadLogError, MissingTopicError
from coordtool.logs.assemble import assemble_recording, lacking_joints, topic_times
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink, TwistSink
from coordtool.logs.jointtopics import split_joint_topics
from coordtool.logs.mcap_scan import McapScan, open_readable
from coordtool.logs.options import DEFAULT_ARM_JOINTS, DEFAULT_WHEEL_JOINTS, ReadOptions
from coordtool.logs.run_topics import TF_STATIC_TOPIC
from coordtool.logs.series import JointSeries, Recording, TimeSource
from coordtool.logs.source import LogSource, open_log
from coordtool.logs.topics import (
    BASE_TYPES,
    JOINT_STATE,
    ROLE_TYPES,
    TF1,
    TF2,
    Role,
    TopicChoice,
    select_topic,
)

__all__ = [
    "DEFAULT_ARM_JOINTS",
    "DEFAULT_WHEEL_JOINTS",
    "ReadOptions",
    "choose_topics",
    "feed_log",
    "handlers",
    "initial_capacity",
    "lacking_joints",
    "make_sinks",
    "no_commands",
    "read_joint_states",
    "read_recording",
    "topic_times",
]

T = TypeVar("T")
_MAX_INITIAL_ROWS = 1 << 14  # rows a buffer starts with at most, whatever the index says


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


def no_commands(source: Path, choice: TopicChoice, label: str) -> MissingTopicError:
    """The error of a log without (or with an ambiguous choice of) the operator's commands."""
    if choice.ambiguous:
        return MissingTopicError(f"{source}: commands: {choice.reason}")
    types = ", ".join(ROLE_TYPES[Role.COMMANDS])
    return MissingTopicError(
        f"{source}: no spaceball topic (no {types}); expected the operator's commands, "
        f"usually on /spacenav/twist (choose another with {label})"
    )


def make_sinks(
    log: LogSource,
    choices: dict[Role, TopicChoice],
    options: ReadOptions,
    spill: Path | None = None,
) -> dict[Role, Sink]:
    """One sink per role whose topic is chosen, sized by the topic's message count.

    With ``spill`` (a folder), the rows of joints, base and end-effector poses go to files
    there as they arrive (row_files.SpillBuffer), and so do the commands' (read back whole
    afterwards: the command stream needs them all).
    """
    counts = {t.name: t.count for t in log.topics}
    sinks: dict[Role, Sink] = {}
    for role, choice in choices.items():
        if choice.topic is None or choice.msgtype is None:
            continue
        topic, msgtype = choice.topic, choice.msgtype
        expect = max(int(counts[topic]), 0)  # a hint: buffers grow to it as messages come
        cap = initial_capacity(expect)
        src = log.path
        if role is Role.COMMANDS:
            sinks[role] = TwistSink(
                src,
                topic,
                msgtype=msgtype,
                joy_scale=options.joy_scale,
                capacity=cap,
                expect=expect,
                spill=spill,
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
                spill=None if spill is None else spill / role.name.lower(),
                expect=expect,
            )
        elif role is Role.BASE:
            sinks[role] = BaseSink(
                src,
                topic,
                msgtype=msgtype,
                base_frame=options.tf_base_frame,
                capacity=cap,
                spill=spill,
                expect=expect,
            )
        else:
            sinks[role] = PoseSink(src, topic, cap, spill, expect)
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
        static = msgtypes.get(TF_STATIC_TOPIC)
        if isinstance(sink, BaseSink) and sink.from_tf and static in (TF2, TF1):
            out[TF_STATIC_TOPIC] = _decoding(log.deserializer(static), sink.push_static)
    return out


def _decoding(
    deserialize: Callable[[bytes | memoryview], object], push: Callable[[object, int], None]
) -> Callable[[bytes | memoryview, int], None]:
    def handle(raw: bytes | memoryview, log_ns: int) -> None:
        push(deserialize(raw), log_ns)

    return handle


def read_recording(path: str | Path, options: ReadOptions | None = None) -> Recording:
    """Read a log once into typed arrays.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder.
        options: joint names, topic overrides, time source; defaults fit the "msu" robot.

    Raises:
        BadLogError: the log is damaged, empty or holds invalid values.
        MissingTopicError: there is no spaceball topic, or a role's topic is ambiguous.
    """
    return feed_log(Path(path), options or ReadOptions(), assemble_recording)


def feed_log(
    path: Path,
    options: ReadOptions,
    assemble: Callable[[LogSource, dict[Role, Sink], ReadOptions, list[str]], T],
    spill: Path | None = None,
) -> T:
    """Open a log, choose its topics, feed every message to its role's sink, assemble.

    The one reading pass of read_recording and of streamed.open_recording (``spill``: the
    folder their sinks write rows to; make_sinks).

    Raises:
        BadLogError, MissingTopicError: as read_recording.
    """
    opened = open_readable(path)
    if isinstance(opened, McapScan):
        raise BadLogError(f"{path}: cannot replay it: {'; '.join(opened.lacking)}")
    with opened as log:
        if log.message_count == 0:
            raise BadLogError(f"{log.path}: the log holds no messages; expected a recording")
        choices = choose_topics(log, options)
        if choices[Role.COMMANDS].topic is None:
            raise no_commands(log.path, choices[Role.COMMANDS], options.label(Role.COMMANDS))
        for role in (Role.JOINTS, Role.WHEELS, Role.BASE):
            if choices[role].ambiguous:
                choices[role].require(log.path)
        notes = [c.note for c in choices.values()]
        if choices[Role.EE_POSE].ambiguous:
            choices.pop(Role.EE_POSE)
        sinks = make_sinks(log, choices, options, spill)
        log.feed(handlers(log, sinks))
        return assemble(log, sinks, options, notes)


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
