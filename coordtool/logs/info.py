"""Describe a log: topics, rates, time range, the topics coordtool would use, what is missing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from coordtool.errors import BadLogError
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink, TwistSink, skipped_note
from coordtool.logs.mcap_scan import McapScan, open_readable
from coordtool.logs.reader import (
    ReadOptions,
    choose_topics,
    handlers,
    lacking_joints,
    make_sinks,
    topic_times,
)
from coordtool.logs.series import LogFormat
from coordtool.logs.source import LogSource, TopicInfo
from coordtool.logs.timing import TIME_OPTION, TopicTime
from coordtool.logs.topics import BASE_TYPES, ODOMETRY, BaseFrom, Role, TopicChoice, select_topic

__all__ = ["LogSummary", "TopicSummary", "describe_log"]

_NS = 1_000_000_000


@dataclass(frozen=True, slots=True)
class TopicSummary:
    """One topic of a log, with times from its messages' log times.

    Attributes:
        name: topic name.
        msgtype: message type, e.g. ``sensor_msgs/msg/JointState``.
        count: number of messages.
        first_s: log time of the first message [s], relative to the log's start.
        last_s: log time of the last message [s], relative to the log's start.
        rate_hz: mean message rate [Hz]; None with fewer than two messages.
    """

    name: str
    msgtype: str
    count: int
    first_s: float | None
    last_s: float | None
    rate_hz: float | None


@dataclass(frozen=True, slots=True)
class LogSummary:
    """What a log holds and what coordtool would take from it.

    Attributes:
        path: the log file or bag folder.
        format: its container format.
        message_count: number of messages.
        start_ns: log time of the first message [ns since the epoch].
        end_ns: log time of the last message [ns since the epoch].
        topics: every topic, sorted by name.
        choices: the topic chosen (or not) for commands, joints, base pose, end-effector pose.
        times: which time each chosen topic's samples take, and why.
        missing: what a replay with a recorded entry needs and the log lacks, one phrase
            each; empty when ready.
        missing_roles: the role of each missing item.
        notes: further facts (optional data absent, joint names seen, frames).
    """

    path: Path
    format: LogFormat
    message_count: int
    start_ns: int
    end_ns: int
    topics: tuple[TopicSummary, ...]
    choices: tuple[TopicChoice, ...]
    times: tuple[TopicTime, ...]
    missing: tuple[str, ...]
    missing_roles: tuple[Role, ...]
    notes: tuple[str, ...]

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message [s]."""
        return (self.end_ns - self.start_ns) / _NS

    @property
    def replay_ready(self) -> bool:
        """Whether the log holds everything a replay with a recorded entry needs."""
        return not self.missing

    @property
    def replay_runs(self) -> bool:
        """Whether a replay runs at all: commands, and arm joints or a base pose."""
        roles = set(self.missing_roles)
        return Role.COMMANDS not in roles and not {Role.JOINTS, Role.BASE} <= roles

    def choice(self, role: Role) -> TopicChoice:
        """The topic choice for one role."""
        return next(c for c in self.choices if c.role is role)


def _scan(
    log: LogSource, sinks: dict[Role, Sink]
) -> tuple[dict[str, tuple[int, int]], dict[str, int]]:
    """One pass: first and last log time and message count of every topic (counted, not
    taken from the index); the chosen topics decoded in full.

    Decoding the chosen topics validates them as read_recording would (lengths, finite
    values, times), so that info reports a log that replay would reject.
    """
    times: dict[str, tuple[int, int]] = {}
    counts: dict[str, int] = {}

    def on_any(topic: str, log_ns: int) -> None:
        times[topic] = (times.get(topic, (log_ns, log_ns))[0], log_ns)
        counts[topic] = counts.get(topic, 0) + 1

    log.feed(handlers(log, sinks), on_any)
    return times, counts


def _validate(sinks: dict[Role, Sink], times: dict[Role, TopicTime]) -> list[str]:
    """Raise BadLogError on invalid samples of any chosen topic but the optional ones.

    Returns:
        Notes on optional topics (the end-effector pose) set aside for invalid samples,
        as read_recording sets them aside.
    """
    notes = []
    for role, sink in sinks.items():
        if isinstance(sink, JointSink):
            sink.arrays("arm", times[role])
            sink.arrays("wheels", times[role])
        elif len(sink) and isinstance(sink, PoseSink):
            try:
                sink.arrays(times[role])
            except BadLogError as err:
                notes.append(f"end-effector pose (optional) not used: {err}")
        elif len(sink) and isinstance(sink, TwistSink | BaseSink):
            sink.arrays(times[role])
    return notes


def _missing(
    choices: dict[Role, TopicChoice], sinks: dict[Role, Sink], options: ReadOptions
) -> tuple[list[tuple[Role, str]], list[str]]:
    """((role, what a replay lacks), further notes)."""
    missing: list[tuple[Role, str]] = []
    notes: list[str] = []
    for role, what in ((Role.COMMANDS, "commands (the spaceball)"), (Role.JOINTS, "arm joints")):
        choice = choices[role]
        if choice.topic is None:
            missing.append((role, f"{what}: {choice.reason}"))
        elif not sinks[role].messages:
            missing.append((role, f"{what}: {choice.topic} holds no messages"))
    joints = sinks.get(Role.JOINTS)
    wheel_sink = sinks.get(Role.WHEELS, joints)
    if isinstance(joints, JointSink) and joints.messages and not len(joints.arm):
        lack = lacking_joints(joints, options.arm_joint_names, options)
        missing.append((Role.JOINTS, f"arm joints: {lack}"))
    if (
        isinstance(wheel_sink, JointSink)
        and wheel_sink.messages
        and options.wheel_joint_names
        and not len(wheel_sink.wheels)
    ):
        lack = lacking_joints(wheel_sink, options.wheel_joint_names, options)
        notes.append(f"wheel joints (optional): {lack}")
    for sink, group in ((joints, 0), (wheel_sink, 1)):
        note = skipped_note(sink, group) if isinstance(sink, JointSink) else None
        if note is not None:
            notes.append(note)
    if isinstance(joints, JointSink) and joints.messages:
        seen = set(joints.seen_names)
        if isinstance(wheel_sink, JointSink):
            seen |= set(wheel_sink.seen_names)
        unused = [k for k, _ in options.joint_map if k not in seen]
        if unused:
            notes.append(f"joint map: {joints.topic} never names {', '.join(unused)}")
    base, base_sink = choices[Role.BASE], sinks.get(Role.BASE)
    wheels = isinstance(wheel_sink, JointSink) and len(wheel_sink.wheels) > 1
    if options.base_from is BaseFrom.WHEELS or (
        wheels
        and (base.topic is None or (isinstance(base_sink, BaseSink) and not len(base_sink)))
        and options.base_from is BaseFrom.AUTO
    ):
        if wheels:
            notes.append(
                f"base pose: integrated from the wheel joints "
                f"{', '.join(options.wheel_joint_names)} (no odometry or /tf used)"
            )
        else:
            flag = options.option_label("base_from")
            missing.append((Role.BASE, f"base pose: {flag} wheels, but no wheel joints"))
    elif base.topic is None:
        missing.append((Role.BASE, f"base pose: {base.reason}"))
    elif isinstance(base_sink, BaseSink) and not len(base_sink):
        if base.msgtype == ODOMETRY:
            missing.append((Role.BASE, f"base pose: {base.topic} holds no messages"))
        else:
            frames = ", ".join(sorted(base_sink.child_frames)) or "none"
            missing.append(
                (
                    Role.BASE,
                    f"base pose: no nav_msgs/msg/Odometry topic and no transform to "
                    f"{options.tf_base_frame} in {base.topic} (its child frames: {frames})",
                )
            )
    if choices[Role.EE_POSE].topic is None:
        notes.append(f"end-effector pose (optional): {choices[Role.EE_POSE].reason}")
    return missing, notes


def describe_log(path: str | Path, options: ReadOptions | None = None) -> LogSummary:
    """Summarise a log for ``coordtool info``; reads it once, decoding the chosen topics.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder.
        options: joint names and topic overrides, as for read_recording.

    Any valid file is described, exit 0: an empty bag, an MCAP of another profile or
    encoding, or without an index (read with a sequential pass, mcap_scan) say in
    ``missing`` what replay lacks. Counts are of the messages read, not the index's.

    Raises:
        BadLogError: the log is damaged, or a chosen topic holds invalid values
            (mismatched lengths, NaN or infinite values, times going back).
        MissingTopicError: a topic override names no topic of a fitting type.
    """
    options = options or ReadOptions()
    path = Path(path)
    opened = open_readable(path)
    if isinstance(opened, McapScan):
        return _describe_scan(path, opened, options)
    with opened as log:
        choices = choose_topics(log, options)
        sinks = make_sinks(log, choices, options)
        times, counts = _scan(log, sinks)
        rules = topic_times(sinks, options.time_source, options.option_label(TIME_OPTION))
        set_aside = _validate(sinks, rules)
        first = [t[0] for t in times.values()]
        start_ns = min(first) if first else 0
        end_ns = max((t[1] for t in times.values()), default=0)
        topics = []
        for t in log.topics:
            topics.append(
                _topic(t.name, t.msgtype, counts.get(t.name, 0), times.get(t.name), start_ns)
            )
        missing, notes = _missing(choices, sinks, options)
        notes += set_aside
        if not counts:
            missing.insert(0, (Role.COMMANDS, "messages: the log holds none"))
        return LogSummary(
            path=log.path,
            format=log.format,
            message_count=sum(counts.values()),
            start_ns=start_ns,
            end_ns=end_ns,
            topics=tuple(topics),
            choices=tuple(choices[r] for r in Role),
            times=tuple(rules[r] for r in Role if r in rules and len(sinks[r])),
            missing=tuple(text for _, text in missing),
            missing_roles=tuple(role for role, _ in missing),
            notes=tuple(notes),
        )


def _topic(
    name: str, msgtype: str, count: int, span: tuple[int, int] | None, start_ns: int
) -> TopicSummary:
    if span is None:
        return TopicSummary(name, msgtype, count, None, None, None)
    first, last = span
    seconds = (last - first) / _NS
    rate = (count - 1) / seconds if count > 1 and seconds > 0 else None
    return TopicSummary(
        name, msgtype, count, (first - start_ns) / _NS, (last - start_ns) / _NS, rate
    )


def _describe_scan(path: Path, scan: McapScan, options: ReadOptions) -> LogSummary:
    """The summary of a valid MCAP file replay cannot read: topics, types, counts, why."""
    first = [t.first_ns for t in scan.topics if t.first_ns is not None]
    start_ns = min(first) if first else 0
    end_ns = max((t.last_ns for t in scan.topics if t.last_ns is not None), default=0)
    infos = [TopicInfo(t.name, t.msgtype, t.count) for t in scan.topics]
    types = {Role.BASE: BASE_TYPES[options.base_from]}
    choices = [
        select_topic(r, infos, options.override(r), types.get(r), options.label(r)) for r in Role
    ]
    spans = {
        t.name: (t.first_ns, t.last_ns)
        for t in scan.topics
        if t.first_ns is not None and t.last_ns is not None
    }
    return LogSummary(
        path=path,
        format=LogFormat.MCAP,
        message_count=scan.message_count,
        start_ns=start_ns,
        end_ns=end_ns,
        topics=tuple(
            _topic(t.name, t.msgtype, t.count, spans.get(t.name), start_ns) for t in scan.topics
        ),
        choices=tuple(choices),
        times=(),
        missing=tuple(f"the file: {why}" for why in scan.lacking),
        missing_roles=tuple(Role.COMMANDS for _ in scan.lacking),
        notes=(f"read with a sequential pass (profile {scan.profile!r}); nothing decoded",),
    )
