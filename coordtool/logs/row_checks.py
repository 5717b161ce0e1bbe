"""A spilled sink's rows -> a RowFile of its series, checked block by block as in memory.

The errors are those the sinks' ``arrays`` raise on the whole series (coordtool.logs
.decoders, joint_sink): the first bad quaternion, else the first NaN or infinite value,
else the first value beyond its bound, each at its sample's index among the kept ones.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from coordtool.logs.buffers import RowBuffer
from coordtool.logs.decoders import (
    BASE_BOUNDS,
    BASE_FIELDS,
    POSE_FIELDS,
    TWIST_FIELDS,
    BaseSink,
    PoseSink,
    TwistSink,
)
from coordtool.logs.joint_sink import JointSink, absent_velocities, joint_columns
from coordtool.logs.row_files import RowFile, RowWriter, SpillBuffer
from coordtool.logs.sink_base import MAX_POSITION, MAX_SPEED
from coordtool.logs.stream_times import StampStats, kept_times, stamp_stats
from coordtool.logs.timing import TimeRule, TopicTime
from coordtool.logs.unwrap import unwrap_continued
from coordtool.logs.validate import (
    backwards_error,
    beyond_error,
    column_limits,
    first_backwards,
    first_bad_quaternion,
    first_beyond,
    first_nonfinite,
    negative_stamp_error,
    nonfinite_error,
    quaternion_error,
)

__all__ = ["Stats", "TimedFile", "base_file", "joint_file", "pose_file", "twist_arrays"]

TimedFile = tuple[np.ndarray, RowFile]
"""(K,) times [ns] of a series' kept samples, and its (K, width) rows in a file."""


class _FirstBad:
    """The first bad sample of each kind over the blocks of a series; raised in order."""

    def __init__(self, source: Path, topic: str, fields: Sequence[str]) -> None:
        self.source, self.topic, self.fields = source, topic, fields
        self.quaternion: tuple[int, float] | None = None
        self.nonfinite: tuple[int, int, float] | None = None
        self.beyond: tuple[int, int, float, float] | None = None

    def quaternions(self, norms: np.ndarray, offset: int) -> None:
        if self.quaternion is None:
            i = first_bad_quaternion(norms)
            if i is not None:
                self.quaternion = (offset + i, float(norms[i]))

    def values(
        self,
        rows: np.ndarray,
        offset: int,
        bound: float | Sequence[float],
        allow_nan: np.ndarray | None = None,
    ) -> None:
        if self.nonfinite is None:
            bad = first_nonfinite(rows, allow_nan)
            if bad is not None:
                self.nonfinite = (offset + bad[0], bad[1], rows[bad])
        if self.nonfinite is None and self.beyond is None:
            big = first_beyond(rows, bound)
            if big is not None:
                limit = float(column_limits(rows, bound)[big[1]])
                self.beyond = (offset + big[0], big[1], float(rows[big]), limit)

    def raise_first(self) -> None:
        if self.quaternion is not None:
            raise quaternion_error(self.source, self.topic, *self.quaternion)
        if self.nonfinite is not None:
            i, j, value = self.nonfinite
            raise nonfinite_error(self.source, self.topic, i, self.fields[j], value)
        if self.beyond is not None:
            i, j, value, limit = self.beyond
            raise beyond_error(self.source, self.topic, i, self.fields[j], value, limit)


Stats = Mapping[RowBuffer, StampStats]
"""The StampStats of spilled buffers read already (stream_times.spilled_topic_times)."""

_Rows = Callable[[np.ndarray, int, _FirstBad, dict[str, float]], np.ndarray]
"""(kept rows of a block, index of its first among the kept, checks, state) -> its rows."""


class _ArrayWriter:
    """RowWriter's interface into an (n, width) array in memory."""

    def __init__(self, n: int, width: int) -> None:
        self.rows, self.n = np.empty((n, width)), 0

    def write(self, rows: np.ndarray) -> None:
        self.rows[self.n : self.n + rows.shape[0]] = rows
        self.n += rows.shape[0]

    def finish(self) -> np.ndarray:
        assert self.n == self.rows.shape[0]
        return self.rows


def _finish(
    sink: TwistSink | JointSink | BaseSink | PoseSink,
    buf: RowBuffer,
    time: TopicTime,
    out: Path | None,
    width: int,
    fields: Sequence[str],
    rows_of: _Rows,
    known: Stats,
) -> tuple[np.ndarray, RowFile | np.ndarray]:
    """The kept samples' times (checked as sink_base.timed_rows does) and rows_of's rows,
    in a file (out) or in memory (out None); ``known``: buffers' StampStats read already."""
    assert isinstance(buf, SpillBuffer)
    source, topic, hint = sink.source, sink.topic, time.log_choice
    stats = None  # log times keep every sample
    kept = len(buf)
    if time.rule is TimeRule.HEADER:
        stats = known[buf] if buf in known else stamp_stats(buf)
        if stats.first_negative >= 0:
            raise negative_stamp_error(source, topic, stats.first_negative, stats.negative, hint)
        kept -= stats.dropped
    checks = _FirstBad(source, topic, fields)
    writer = RowWriter(out, width) if out is not None else _ArrayWriter(kept, width)
    t_all = np.empty(kept, dtype=np.int64)
    offset = 0
    last: int | None = None  # the kept time before the block
    backwards: tuple[int, int, int] | None = None
    state: dict[str, float] = {}
    for (a, times), (_, raw) in zip(buf.time_blocks(), buf.blocks(), strict=True):
        keep, t_ns = kept_times(stats, time, a, times)
        if backwards is None and t_ns.size:  # validate.check_times across the blocks
            t = t_ns if last is None else np.concatenate([[last], t_ns])
            i = first_backwards(t)
            if i is not None:
                backwards = (offset + i - (last is not None), int(t[i]), int(t[i - 1]))
            last = int(t_ns[-1])
        t_all[offset : offset + t_ns.size] = t_ns
        rows = raw if keep.all() else raw[keep]
        writer.write(rows_of(rows, offset, checks, state))
        offset += rows.shape[0]
    buf.discard()  # its rows are in out now
    if backwards is not None:
        raise backwards_error(source, topic, *backwards, hint)
    checks.raise_first()
    return t_all, writer.finish()


def joint_file(
    sink: JointSink, group: str, time: TopicTime, out: Path, known: Stats
) -> TimedFile | None:
    """JointSink.arrays(group, time) into a file: (t_ns, rows q | qd), or None."""
    buf, names = (sink.arm, sink.arm_names) if group == "arm" else (sink.wheels, sink.wheel_names)
    if not len(buf):
        return None
    n = len(names)
    fields, bound = joint_columns(names)

    def rows_of(rows: np.ndarray, offset: int, checks: _FirstBad, _: dict) -> np.ndarray:
        checks.values(rows, offset, bound, absent_velocities(rows, n))
        return rows

    t_ns, rows = _finish(sink, buf, time, out, 2 * n, fields, rows_of, known)
    assert isinstance(rows, RowFile)
    return None if not t_ns.size else (t_ns, rows)


def _unwrap(theta: np.ndarray, state: dict[str, float]) -> np.ndarray:
    """np.unwrap of a series given block by block: the same numbers (state carries over)."""
    if not theta.size:
        return theta
    if "last" in state:  # from the block before's last sample and running correction
        out, total = unwrap_continued(np.concatenate([[state["last"]], theta]), state["sum"])
        out, total = out[1:], total[1:]
    else:
        out, total = unwrap_continued(theta)
        out[0] = theta[0]  # np.unwrap leaves the first as it is (a -0.0 too)
    state["last"], state["sum"] = float(theta[-1]), float(total[-1])
    return out


def base_file(sink: BaseSink, time: TopicTime, out: Path, known: Stats) -> TimedFile:
    """BaseSink.arrays(time) into a file: (t_ns, rows x, y, yaw unwrapped, v, omega)."""

    def rows_of(rows: np.ndarray, offset: int, checks: _FirstBad, state: dict) -> np.ndarray:
        checks.quaternions(rows[:, 5], offset)
        rows = rows[:, :5].copy()
        checks.values(rows, offset, BASE_BOUNDS, sink.allow_nan(rows))
        rows[:, 2] = _unwrap(rows[:, 2], state)
        return rows

    t_ns, rows = _finish(sink, sink.buffer, time, out, 5, BASE_FIELDS, rows_of, known)
    assert isinstance(rows, RowFile)
    return t_ns, rows


def pose_file(sink: PoseSink, time: TopicTime, out: Path, known: Stats) -> TimedFile:
    """PoseSink.arrays(time) into a file: (t_ns, rows of T row by row)."""

    def rows_of(rows: np.ndarray, offset: int, checks: _FirstBad, _: dict) -> np.ndarray:
        checks.quaternions(rows[:, 16], offset)
        checks.values(rows[:, :16], offset, MAX_POSITION)
        return rows[:, :16]

    t_ns, rows = _finish(sink, sink.buffer, time, out, 16, POSE_FIELDS, rows_of, known)
    assert isinstance(rows, RowFile)
    return t_ns, rows


def twist_arrays(sink: TwistSink, time: TopicTime, known: Stats) -> tuple[np.ndarray, np.ndarray]:
    """TwistSink.arrays(time) of a spilled sink: (N,) times [ns], (N, 6) twists in memory."""

    def rows_of(rows: np.ndarray, offset: int, checks: _FirstBad, _: dict) -> np.ndarray:
        checks.values(rows, offset, MAX_SPEED)
        return rows

    t_ns, rows = _finish(sink, sink.buffer, time, None, 6, TWIST_FIELDS, rows_of, known)
    assert isinstance(rows, np.ndarray)
    return t_ns, rows
