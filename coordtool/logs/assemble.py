"""A read log's sinks -> a Recording: validated series on one time base, with notes."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol, TypeVar

import numpy as np

from coordtool.errors import BadLogError, MissingTopicError
from coordtool.logs.buffers import RowBuffer
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink, TwistSink, skipped_note
from coordtool.logs.jointnames import describe_map, suggest_joint_map
from coordtool.logs.options import ReadOptions
from coordtool.logs.run_topics import TF_STATIC_TOPIC
from coordtool.logs.series import (
    BasePoseSeries,
    JointSeries,
    PoseSeries,
    Recording,
    TimeSource,
    TwistSeries,
)
from coordtool.logs.source import LogSource
from coordtool.logs.timing import TIME_OPTION, TopicTime, align_clocks, clock_offset_ns, decide_time
from coordtool.logs.topics import Role

__all__ = [
    "Finishers",
    "Timed",
    "assemble_recording",
    "assemble_with",
    "base_notes",
    "commands_sink",
    "joint_notes",
    "lacking_joints",
    "on_one_clock",
    "timed_messages",
    "topic_times",
]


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

    def offset_ns(sink: Sink) -> int:
        return clock_offset_ns(np.concatenate(sink.stamps()), np.concatenate(sink.log_times()))

    return on_one_clock(sinks, times, offset_ns)


def timed_messages(sink: Sink) -> RowBuffer:
    """The buffer of a sink that has a time for every message (what its stamps() are)."""
    if isinstance(sink, JointSink):
        return sink.received
    assert isinstance(sink, TwistSink | BaseSink | PoseSink)
    return sink.buffer


def on_one_clock(
    sinks: dict[Role, Sink], times: Mapping[str, TopicTime], offset_ns: Callable[[Sink], int]
) -> dict[Role, TopicTime]:
    """Every role's rule, with its topic's clock offset when the topics mix header stamps
    and log times (timing.align_clocks; ``offset_ns`` of a sink is asked for only then)."""
    # topics without samples have no clock to align
    sampled = {sink.topic: sink for sink in sinks.values() if len(timed_messages(sink))}
    aligned = align_clocks({t: times[t] for t in sampled}, lambda t: offset_ns(sampled[t]))
    return {role: aligned.get(sink.topic, times[sink.topic]) for role, sink in sinks.items()}


def joint_notes(sink: JointSink, options: ReadOptions, wheels: bool, arm: bool = True) -> list[str]:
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


def base_notes(sink: BaseSink, options: ReadOptions) -> list[str]:
    """What the notes say of the base pose's topic: where the pose came from, or why none."""
    if len(sink):
        if sink.frame_id and sink.child_frame_id:
            return [f"base pose: {sink.child_frame_id} in {sink.frame_id} from {sink.topic}"]
        return []
    frames = ", ".join(sorted(sink.child_frames)) or "none"
    return [
        f"base pose: no transform to {options.tf_base_frame} on {sink.topic}; "
        f"child frames there: {frames}"
    ]


def _no_base_frame(log: LogSource, sink: BaseSink, options: ReadOptions) -> MissingTopicError:
    """The error of a base frame the caller named that the /tf topic never reaches."""
    frame = options.tf_base_frame
    return MissingTopicError(
        f"{log.path}: {options.option_label('base_frame')} {frame}: {sink.topic} has no "
        f"transform to it (nor to a frame above it on {TF_STATIC_TOPIC}); expected one of "
        f"its child frames: {', '.join(sorted(sink.child_frames)) or 'none'}"
    )


def commands_sink(log: LogSource, sinks: dict[Role, Sink]) -> TwistSink:
    """The operator's commands' sink, which must hold messages.

    Raises:
        MissingTopicError: the chosen topic holds none.
    """
    cmd = sinks[Role.COMMANDS]
    assert isinstance(cmd, TwistSink)
    if not len(cmd):
        raise MissingTopicError(
            f"{log.path}: {cmd.topic}: the spaceball topic holds no messages; "
            "expected the operator's commands"
        )
    return cmd


Timed = tuple[np.ndarray, Callable[[np.ndarray], object]]
"""(K,) times [ns] of a series' kept samples, and what makes the series of their times
t_s [s] (counted from the recording's first sample): held whole, or its rows in a file."""

R = TypeVar("R")


class Finishers(Protocol):
    """How validated sinks become series: held whole (assemble_recording) or in files.

    Each method checks its sink's samples as the sink's ``arrays`` does, with its errors.
    """

    def topic_times(
        self, sinks: dict[Role, Sink], source: TimeSource, label: str
    ) -> dict[Role, TopicTime]:
        """The time rule of every role (topic_times)."""
        ...

    def commands(self, sink: TwistSink, time: TopicTime) -> Timed:
        """The operator's twists, a TwistSeries."""
        ...

    def joints(self, sink: JointSink, group: str, time: TopicTime) -> Timed | None:
        """The "arm" or "wheels" joint states, or None where there are none."""
        ...

    def base(self, sink: BaseSink, time: TopicTime) -> Timed:
        """The base pose (a sink with samples)."""
        ...

    def pose(self, sink: PoseSink, time: TopicTime) -> Timed:
        """The end-effector pose (a sink with samples)."""
        ...


class _Whole:
    """Finishers of sinks held in memory: their own arrays, copied into series."""

    def topic_times(
        self, sinks: dict[Role, Sink], source: TimeSource, label: str
    ) -> dict[Role, TopicTime]:
        return topic_times(sinks, source, label)

    def commands(self, sink: TwistSink, time: TopicTime) -> Timed:
        t_ns, twist = sink.arrays(time)
        return t_ns, lambda t_s: TwistSeries(sink.topic, sink.frame_id, t_s, twist.copy())

    def joints(self, sink: JointSink, group: str, time: TopicTime) -> Timed | None:
        a = sink.arrays(group, time)
        if a is None:
            return None
        t_ns, names, q, qd = a
        return t_ns, lambda t_s: JointSeries(sink.topic, t_s, names, q.copy(), qd.copy())

    def base(self, sink: BaseSink, time: TopicTime) -> Timed:
        t_ns, b = sink.arrays(time)
        frames = sink.frame_id, sink.child_frame_id
        return t_ns, lambda t_s: BasePoseSeries(
            sink.topic, *frames, t_s, *(b[:, j].copy() for j in range(5))
        )

    def pose(self, sink: PoseSink, time: TopicTime) -> Timed:
        t_ns, T = sink.arrays(time)
        return t_ns, lambda t_s: PoseSeries(sink.topic, sink.frame_id, t_s, T.copy())


def assemble_recording(
    log: LogSource, sinks: dict[Role, Sink], options: ReadOptions, notes: list[str]
) -> Recording:
    """Validate every sink and turn its buffers into series on one time base."""
    return assemble_with(log, sinks, options, notes, _Whole(), Recording)


def assemble_with(
    log: LogSource,
    sinks: dict[Role, Sink],
    options: ReadOptions,
    notes: list[str],
    finish: Finishers,
    make: Callable[..., R],
) -> R:
    """Validate every sink with ``finish`` and ``make`` the recording of its series.

    ``make`` takes Recording's fields by name (Recording, streamed.StreamedRecording).
    """
    cmd = commands_sink(log, sinks)
    times = finish.topic_times(sinks, options.time_source, options.option_label(TIME_OPTION))
    notes += [t.note for t in times.values()]
    series: dict[str, Timed | None] = {"commands": finish.commands(cmd, times[Role.COMMANDS])}
    joints = sinks.get(Role.JOINTS)
    wheel_sink = sinks.get(Role.WHEELS, joints)
    if isinstance(joints, JointSink):
        series["arm"] = finish.joints(joints, "arm", times[Role.JOINTS])
        notes += joint_notes(joints, options, wheel_sink is joints)
    if isinstance(wheel_sink, JointSink):
        role = Role.WHEELS if Role.WHEELS in sinks else Role.JOINTS
        series["wheels"] = finish.joints(wheel_sink, "wheels", times[role])
        if wheel_sink is not joints:
            notes += joint_notes(wheel_sink, options, True, arm=False)
    base_sink = sinks.get(Role.BASE)
    if isinstance(base_sink, BaseSink):
        if len(base_sink):
            series["base"] = finish.base(base_sink, times[Role.BASE])
        elif base_sink.from_tf and options.base_frame is not None:  # named, not there
            raise _no_base_frame(log, base_sink, options)
        notes += base_notes(base_sink, options)
    pose_sink = sinks.get(Role.EE_POSE)
    if isinstance(pose_sink, PoseSink) and len(pose_sink):
        try:
            series["ee_pose"] = finish.pose(pose_sink, times[Role.EE_POSE])
        except BadLogError as err:  # optional: set aside with the reason, not fatal
            notes.append(f"end-effector pose (optional) not used: {err}")
    timed = {name: s for name, s in series.items() if s is not None}
    t0 = int(min(int(t[0]) for t, _ in timed.values() if t.size))
    fields = {name: of((t_ns - t0).astype(np.float64) / 1e9) for name, (t_ns, of) in timed.items()}
    return make(
        path=log.path,
        format=log.format,
        t0_ns=t0,
        commands=fields["commands"],
        arm=fields.get("arm"),
        wheels=fields.get("wheels"),
        base=fields.get("base"),
        ee_pose=fields.get("ee_pose"),
        notes=tuple(notes),
    )
