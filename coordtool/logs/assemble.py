"""A read log's sinks -> a Recording: validated series on one time base, with notes."""

from __future__ import annotations

import numpy as np

from coordtool.errors import BadLogError, MissingTopicError
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink, TwistSink, skipped_note
from coordtool.logs.jointnames import describe_map, suggest_joint_map
from coordtool.logs.options import ReadOptions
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
    "assemble_recording",
    "base_notes",
    "commands_sink",
    "joint_notes",
    "lacking_joints",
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
    # topics without samples have no clock to align
    offsets = {}
    for sink in sinks.values():
        stamps, logs = np.concatenate(sink.stamps()), np.concatenate(sink.log_times())
        if stamps.size:
            offsets[sink.topic] = clock_offset_ns(stamps, logs)
    aligned = align_clocks({t: times[t] for t in offsets}, offsets)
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
        f"base pose: no transform to {options.base_frame} on {sink.topic}; "
        f"child frames there: {frames}"
    ]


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


def assemble_recording(
    log: LogSource, sinks: dict[Role, Sink], options: ReadOptions, notes: list[str]
) -> Recording:
    """Validate every sink and turn its buffers into series on one time base."""
    cmd = commands_sink(log, sinks)
    times = topic_times(sinks, options.time_source, options.option_label(TIME_OPTION))
    notes += [t.note for t in times.values()]
    cmd_t, cmd_twist = cmd.arrays(times[Role.COMMANDS])
    timed: list[np.ndarray] = [cmd_t]
    arm = wheels = base = pose = None
    joints = sinks.get(Role.JOINTS)
    wheel_sink = sinks.get(Role.WHEELS, joints)
    if isinstance(joints, JointSink):
        arm = joints.arrays("arm", times[Role.JOINTS])
        notes += joint_notes(joints, options, wheel_sink is joints)
    if isinstance(wheel_sink, JointSink):
        role = Role.WHEELS if Role.WHEELS in sinks else Role.JOINTS
        wheels = wheel_sink.arrays("wheels", times[role])
        if wheel_sink is not joints:
            notes += joint_notes(wheel_sink, options, True, arm=False)
    if isinstance(joints, JointSink) or isinstance(wheel_sink, JointSink):
        timed += [a[0] for a in (arm, wheels) if a is not None]
    base_sink = sinks.get(Role.BASE)
    if isinstance(base_sink, BaseSink):
        if len(base_sink):
            base = base_sink.arrays(times[Role.BASE])
            timed.append(base[0])
        notes += base_notes(base_sink, options)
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
