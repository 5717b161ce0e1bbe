"""Describe a log: topics, rates, time range, the topics coordtool would use, what is missing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from coordtool.errors import BadLogError
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink, TwistSink
from coordtool.logs.reader import (
    ReadOptions,
    choose_topics,
    handlers,
    lacking_joints,
    make_sinks,
    topic_times,
)
from coordtool.logs.series import LogFormat
from coordtool.logs.source import LogSource, open_log
from coordtool.logs.timing import TopicTime
from coordtool.logs.topics import ODOMETRY, BaseFrom, Role, TopicChoice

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


def _scan(log: LogSource, sinks: dict[Role, Sink]) -> dict[str, tuple[int, int]]:
    """One pass: first and last log time of every topic; the chosen topics decoded in full.

    Decoding the chosen topics validates them as read_recording would (lengths, finite
    values, times), so that info reports a log that replay would reject.
    """
    times: dict[str, tuple[int, int]] = {}

    def on_any(topic: str, log_ns: int) -> None:
        times[topic] = (times.get(topic, (log_ns, log_ns))[0], log_ns)

    log.feed(handlers(log, sinks), on_any)
    return times


def _validate(sinks: dict[Role, Sink], times: dict[Role, TopicTime]) -> None:
    """Raise BadLogError on invalid samples of any chosen topic."""
    for role, sink in sinks.items():
        if isinstance(sink, JointSink):
            sink.arrays("arm", times[role])
            sink.arrays("wheels", times[role])
        elif len(sink) and isinstance(sink, TwistSink | BaseSink | PoseSink):
            sink.arrays(times[role])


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
            missing.append((Role.BASE, "base pose: --base-from wheels, but no wheel joints"))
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
                    f"{options.base_frame} in {base.topic} (its child frames: {frames})",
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

    Raises:
        BadLogError: the log is damaged, holds no messages, or a chosen topic holds
            invalid values (mismatched lengths, NaN or infinite values, times going back).
        MissingTopicError: a topic override names no topic of a fitting type.
    """
    options = options or ReadOptions()
    with open_log(path) as log:
        if log.message_count == 0:
            raise BadLogError(f"{log.path}: the log holds no messages; expected a recording")
        choices = choose_topics(log, options)
        sinks = make_sinks(log, choices, options)
        times = _scan(log, sinks)
        rules = topic_times(sinks, options.time_source)
        _validate(sinks, rules)
        start_ns, end_ns = log.time_range_ns
        topics = []
        for t in log.topics:
            first, last = times.get(t.name, (None, None))
            span = (last - first) / _NS if first is not None and last is not None else 0.0
            topics.append(
                TopicSummary(
                    t.name,
                    t.msgtype,
                    t.count,
                    None if first is None else (first - start_ns) / _NS,
                    None if last is None else (last - start_ns) / _NS,
                    (t.count - 1) / span if t.count > 1 and span > 0 else None,
                )
            )
        missing, notes = _missing(choices, sinks, options)
        return LogSummary(
            path=log.path,
            format=log.format,
            message_count=log.message_count,
            start_ns=start_ns,
            end_ns=end_ns,
            topics=tuple(topics),
            choices=tuple(choices[r] for r in Role),
            times=tuple(rules[r] for r in Role if r in rules and len(sinks[r])),
            missing=tuple(text for _, text in missing),
            missing_roles=tuple(role for role, _ in missing),
            notes=tuple(notes),
        )
