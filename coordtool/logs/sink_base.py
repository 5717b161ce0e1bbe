"""What every sink of a log's messages shares: the Sink protocol, header stamps, timed rows."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import numpy as np

from coordtool.core.run_limits import MAX_POSITION, MAX_SPEED
from coordtool.logs.buffers import RowBuffer
from coordtool.logs.timing import TimeRule, TopicTime, sample_times
from coordtool.logs.validate import check_stamps, check_times

__all__ = ["MAX_POSITION", "MAX_SPEED", "Msg", "OneBuffer", "Sink", "header_stamp", "timed_rows"]

# rosbags builds message classes at run time, so messages are typed Any here and nowhere
# else: every sink turns them into numpy rows at once.
Msg = Any
_NS = 1_000_000_000


class Sink(Protocol):
    """Collects the samples of one topic while the log streams past."""

    topic: str
    messages: int  # messages pushed, whether or not they gave a sample
    stamped: bool  # whether its messages have a header stamp

    def stamps(self) -> tuple[np.ndarray, ...]:
        """(N_i,) header stamps [ns] of each series it collects (0 where unset)."""

    def log_times(self) -> tuple[np.ndarray, ...]:
        """(N_i,) log times [ns] of each series it collects."""

    def push(self, msg: Msg, log_ns: int) -> None:
        """Take one decoded message logged at log_ns."""

    def __len__(self) -> int:
        """Number of samples kept."""


class OneBuffer:
    """What a sink whose samples are the rows of one buffer has of Sink: count and times."""

    buffer: RowBuffer

    def __len__(self) -> int:
        return len(self.buffer)

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.times(),)

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.log_times(),)


def header_stamp(header: Msg) -> int:
    """Header stamp [ns] (0 when unset); which time a sample takes is decided per topic."""
    return int(header.stamp.sec * _NS + header.stamp.nanosec)


def timed_rows(
    source: Path, topic: str, buf: RowBuffer, time: TopicTime
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) validated times [ns] and (K, width) rows kept under the topic's time rule."""
    if time.rule is TimeRule.HEADER:
        check_stamps(source, topic, buf.times(), time.log_choice)
    keep, t_ns = sample_times(buf.times(), buf.log_times(), time)
    rows = buf.values()[keep] if not keep.all() else buf.values()
    check_times(source, topic, t_ns, time.log_choice)
    return t_ns, rows
