"""Read a log in bounded memory: the series' rows in files, given back block by block.

``open_recording`` reads the log once, as ``read_recording`` does (the same topics, time
rules, checks, errors and notes), but the rows of the joint states, base and end-effector
poses go to files of a temporary folder (beside the result folder, for a replay) while
the log streams past. So do the operator's commands while reading; they are then read
back whole (seven floats a message: the command stream needs them all). In memory stay
every series' sample times (one float a sample, to find a block by time).
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from coordtool.atomic import temp_sibling
from coordtool.logs.assemble import Timed, assemble_with
from coordtool.logs.decoders import BaseSink, JointSink, PoseSink, Sink, TwistSink
from coordtool.logs.options import ReadOptions
from coordtool.logs.reader import feed_log
from coordtool.logs.row_checks import Stats, base_file, joint_file, pose_file, twist_arrays
from coordtool.logs.row_files import RowFile, spill_error
from coordtool.logs.series import (
    BasePoseSeries,
    JointSeries,
    LogFormat,
    PoseSeries,
    Recording,
    TimeSource,
    TwistSeries,
)
from coordtool.logs.stream_times import spilled_topic_times
from coordtool.logs.timing import TopicTime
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
    path: str | Path, options: ReadOptions | None = None, beside: Path | None = None
) -> Iterator[StreamedRecording]:
    """Read a log once, its rows into files; the recording while the block runs.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder.
        options: as read_recording's.
        beside: the temporary folder of the rows goes beside this path (a result folder),
            named as atomic.temp_sibling names it, so that if this process is killed the
            next atomic.remove_stale of that path (a writer's folder_lock) removes it; in
            the system's temporary folder (``coordtool-rows-*``) when None. It is removed
            when the block ends.

    Raises:
        BadLogError, MissingTopicError: as read_recording.
        CoordtoolError: the temporary folder cannot be written (one line naming it).
    """
    options = options or ReadOptions()
    path = Path(path)
    try:
        if beside is None:
            spill = Path(tempfile.mkdtemp(prefix="coordtool-rows-"))
        else:
            spill = temp_sibling(beside, directory=True)
    except OSError as err:
        where = Path(tempfile.gettempdir()) if beside is None else Path(beside).parent
        raise spill_error(where, err) from err
    try:
        # read_recording's assembly (assemble.assemble_with), the rows checked into files
        assemble = partial(assemble_with, finish=_ToFiles(spill), make=StreamedRecording)
        yield feed_log(path, options, assemble, spill)
    finally:
        shutil.rmtree(spill, ignore_errors=True)


class _ToFiles:
    """assemble.Finishers of spilled sinks: each series' rows checked into a file of spill."""

    def __init__(self, spill: Path) -> None:
        self.spill = spill
        self.known: Stats = {}  # the StampStats topic_times read, for the series' checks

    def topic_times(
        self, sinks: dict[Role, Sink], source: TimeSource, label: str
    ) -> dict[Role, TopicTime]:
        times, self.known = spilled_topic_times(sinks, source, label)
        return times

    def commands(self, sink: TwistSink, time: TopicTime) -> Timed:
        t_ns, twist = twist_arrays(sink, time, self.known)  # read back whole: new arrays
        return t_ns, lambda t_s: TwistSeries(sink.topic, sink.frame_id, t_s, twist)

    def joints(self, sink: JointSink, group: str, time: TopicTime) -> Timed | None:
        a = joint_file(sink, group, time, self.spill / f"{group}.final", self.known)
        if a is None:
            return None
        names = sink.arm_names if group == "arm" else sink.wheel_names
        return a[0], lambda t_s: JointFile(sink.topic, names, t_s, a[1])

    def base(self, sink: BaseSink, time: TopicTime) -> Timed:
        t_ns, rows = base_file(sink, time, self.spill / "base.final", self.known)
        frames = sink.frame_id, sink.child_frame_id
        return t_ns, lambda t_s: BaseFile(sink.topic, *frames, t_s, rows)

    def pose(self, sink: PoseSink, time: TopicTime) -> Timed:
        t_ns, rows = pose_file(sink, time, self.spill / "pose.final", self.known)
        return t_ns, lambda t_s: PoseFile(sink.topic, sink.frame_id, t_s, rows)
