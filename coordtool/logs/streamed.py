"""Read a log in bounded memory: the series' rows in files, given back block by block.

``open_recording`` reads the log once, as ``read_recording`` does (the same topics, time
rules, checks, errors and notes), but the rows of the joint states, base and end-effector
poses go to files of a temporary folder while the log streams past. So do the operator's
commands while reading; they are then read back whole (seven floats a message: the command
stream needs them all). In memory stay every series' sample times (one float a sample, to
find a block by time).
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from coordtool.errors import BadLogError
from coordtool.logs.assemble import base_notes, commands_sink, joint_notes
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink
from coordtool.logs.options import ReadOptions
from coordtool.logs.reader import feed_log
from coordtool.logs.row_checks import TimedFile, base_file, joint_file, pose_file, twist_arrays
from coordtool.logs.row_files import RowFile, spill_error
from coordtool.logs.series import (
    BasePoseSeries,
    JointSeries,
    LogFormat,
    PoseSeries,
    Recording,
    TwistSeries,
)
from coordtool.logs.source import LogSource
from coordtool.logs.stream_times import spilled_topic_times
from coordtool.logs.timing import TIME_OPTION
from coordtool.logs.topics import Role

__all__ = ["BaseFile", "JointFile", "PoseFile", "StreamedRecording", "open_recording"]


@dataclass(frozen=True, slots=True)
class JointFile:
    """A JointSeries whose rows (q | qd) are in a file; t_s in memory."""

    topic: str
    names: tuple[str, ...]
    t_s: np.ndarray
    rows: RowFile

    def block(self, a: int, b: int) -> JointSeries:
        """Samples a..b as a JointSeries."""
        rows, n = self.rows.read(a, b), len(self.names)
        return JointSeries(self.topic, self.t_s[a:b], self.names, rows[:, :n], rows[:, n:])

    def load(self) -> JointSeries:
        """The whole series in memory."""
        return self.block(0, self.t_s.size)


@dataclass(frozen=True, slots=True)
class BaseFile:
    """A BasePoseSeries whose rows (x, y, theta, v, omega) are in a file; t_s in memory."""

    topic: str
    frame_id: str
    child_frame_id: str
    t_s: np.ndarray
    rows: RowFile

    def block(self, a: int, b: int) -> BasePoseSeries:
        """Samples a..b as a BasePoseSeries."""
        r = self.rows.read(a, b)
        columns = (r[:, j].copy() for j in range(5))
        return BasePoseSeries(
            self.topic, self.frame_id, self.child_frame_id, self.t_s[a:b], *columns
        )

    def load(self) -> BasePoseSeries:
        """The whole series in memory."""
        return self.block(0, self.t_s.size)


@dataclass(frozen=True, slots=True)
class PoseFile:
    """A PoseSeries whose rows (T row by row) are in a file; t_s in memory."""

    topic: str
    frame_id: str
    t_s: np.ndarray
    rows: RowFile

    def block(self, a: int, b: int) -> PoseSeries:
        """Samples a..b as a PoseSeries."""
        return PoseSeries(
            self.topic, self.frame_id, self.t_s[a:b], self.rows.read(a, b).reshape(-1, 4, 4)
        )

    def load(self) -> PoseSeries:
        """The whole series in memory."""
        return self.block(0, self.t_s.size)


@dataclass(frozen=True, slots=True)
class StreamedRecording:
    """A Recording whose joint states and poses are read back from files, block by block.

    Attributes: those of Recording; arm, wheels, base and ee_pose in files (valid while
    the ``open_recording`` block that made it runs).
    """

    path: Path
    format: LogFormat
    t0_ns: int
    commands: TwistSeries
    arm: JointFile | None
    wheels: JointFile | None
    base: BaseFile | None
    ee_pose: PoseFile | None
    notes: tuple[str, ...]

    def load(self) -> Recording:
        """The Recording read_recording gives: every series in memory."""
        return Recording(
            self.path,
            self.format,
            self.t0_ns,
            self.commands,
            None if self.arm is None else self.arm.load(),
            None if self.wheels is None else self.wheels.load(),
            None if self.base is None else self.base.load(),
            None if self.ee_pose is None else self.ee_pose.load(),
            self.notes,
        )


@contextmanager
def open_recording(
    path: str | Path, options: ReadOptions | None = None, spill_dir: Path | None = None
) -> Iterator[StreamedRecording]:
    """Read a log once, its rows into files; the recording while the block runs.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder.
        options: as read_recording's.
        spill_dir: where the temporary folder of the rows goes (the system's by default);
            it is removed when the block ends.

    Raises:
        BadLogError, MissingTopicError: as read_recording.
        CoordtoolError: the temporary folder cannot be written (one line naming it).
    """
    options = options or ReadOptions()
    path = Path(path)
    try:
        folder = tempfile.TemporaryDirectory(prefix="coordtool-rows-", dir=spill_dir)
    except OSError as err:
        raise spill_error(Path(spill_dir or tempfile.gettempdir()), err) from err
    with folder as tmp:
        spill = Path(tmp)
        assemble = partial(_assemble, spill=spill)
        yield feed_log(path, options, assemble, spill)


def _assemble(
    log: LogSource, sinks: dict[Role, Sink], options: ReadOptions, notes: list[str], spill: Path
) -> StreamedRecording:
    """assemble.assemble_recording, the rows of joints and poses into files."""
    cmd = commands_sink(log, sinks)
    times, known = spilled_topic_times(
        sinks, options.time_source, options.option_label(TIME_OPTION)
    )
    notes += [t.note for t in times.values()]
    cmd_t, cmd_twist = twist_arrays(cmd, times[Role.COMMANDS], known)
    timed: list[np.ndarray] = [cmd_t]
    arm = wheels = base = pose = None
    joints = sinks.get(Role.JOINTS)
    wheel_sink = sinks.get(Role.WHEELS, joints)
    if isinstance(joints, JointSink):
        arm = joint_file(joints, "arm", times[Role.JOINTS], spill / "arm.final", known)
        notes += joint_notes(joints, options, wheel_sink is joints)
    if isinstance(wheel_sink, JointSink):
        role = Role.WHEELS if Role.WHEELS in sinks else Role.JOINTS
        wheels = joint_file(wheel_sink, "wheels", times[role], spill / "wheels.final", known)
        if wheel_sink is not joints:
            notes += joint_notes(wheel_sink, options, True, arm=False)
    timed += [a[0] for a in (arm, wheels) if a is not None]
    base_sink = sinks.get(Role.BASE)
    if isinstance(base_sink, BaseSink):
        if len(base_sink):
            base = base_file(base_sink, times[Role.BASE], spill / "base.final", known)
            timed.append(base[0])
        notes += base_notes(base_sink, options)
    pose_sink = sinks.get(Role.EE_POSE)
    if isinstance(pose_sink, PoseSink) and len(pose_sink):
        try:
            pose = pose_file(pose_sink, times[Role.EE_POSE], spill / "pose.final", known)
        except BadLogError as err:  # optional: set aside with the reason, not fatal
            notes.append(f"end-effector pose (optional) not used: {err}")
        else:
            timed.append(pose[0])
    t0 = int(min(int(t[0]) for t in timed if t.size))

    def rel(t_ns: np.ndarray) -> np.ndarray:
        return (t_ns - t0).astype(np.float64) / 1e9

    def joint(a: TimedFile | None, sink: Sink | None, group: str) -> JointFile | None:
        if a is None or not isinstance(sink, JointSink):
            return None
        names = sink.arm_names if group == "arm" else sink.wheel_names
        return JointFile(sink.topic, names, rel(a[0]), a[1])

    base_series = None
    if base is not None and isinstance(base_sink, BaseSink):
        base_series = BaseFile(
            base_sink.topic, base_sink.frame_id, base_sink.child_frame_id, rel(base[0]), base[1]
        )
    pose_series = None
    if pose is not None and isinstance(pose_sink, PoseSink):
        pose_series = PoseFile(pose_sink.topic, pose_sink.frame_id, rel(pose[0]), pose[1])
    return StreamedRecording(
        path=log.path,
        format=log.format,
        t0_ns=t0,
        commands=TwistSeries(cmd.topic, cmd.frame_id, rel(cmd_t), cmd_twist),
        arm=joint(arm, joints, "arm"),
        wheels=joint(wheels, wheel_sink, "wheels"),
        base=base_series,
        ee_pose=pose_series,
        notes=tuple(notes),
    )
