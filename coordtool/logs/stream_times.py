"""Time rules of spilled topics, from their times read back block by block.

The rules, reasons and dropped counts are timing.decide_rule's and the kept samples
timing.sample_times', computed from a few numbers per series (StampStats, read once and
only under header stamps) instead of the whole stamp array; the clock offsets (a median)
read the stamps whole, only for a log that mixes header stamps and log times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coordtool.logs.assemble import on_one_clock, timed_messages
from coordtool.logs.buffers import RowBuffer
from coordtool.logs.decoders import Sink
from coordtool.logs.row_files import SpillBuffer
from coordtool.logs.series import TimeSource
from coordtool.logs.timing import (
    SIM_START_S,
    TimeRule,
    TopicTime,
    clock_offset_ns,
    decide_rule,
)
from coordtool.logs.topics import Role

__all__ = ["StampStats", "kept_times", "spilled_topic_times", "stamp_stats"]

_NS = 1_000_000_000


@dataclass(slots=True)
class StampStats:
    """What decide_rule and sample_times need of a topic's header stamps (in log order).

    Attributes:
        n: samples; zeros_before, zeros_after: zero stamps before and after the first
        non-zero one (all zeros are "before" when there is none); first_nonzero: its index
        (-1: none) and first_value its stamp; minimum: the smallest stamp (0 when none);
        first_negative: index of the first negative stamp (-1: none), negative its stamp.
    """

    n: int = 0
    zeros_before: int = 0
    zeros_after: int = 0
    first_nonzero: int = -1
    first_value: int = 0
    minimum: int = 0
    first_negative: int = -1
    negative: int = 0

    @property
    def nonzero(self) -> bool:
        """Whether some stamp is not zero (timing.StampSummary)."""
        return self.first_nonzero >= 0

    @property
    def zero_minimum(self) -> bool:
        """Whether the smallest stamp is zero (timing.StampSummary)."""
        return self.n > 0 and self.minimum == 0

    @property
    def _dropped_from(self) -> int | None:
        """timing._zero_dropped's rule: the first sample whose zero stamp is dropped.

        None: none is (no zero stamp, or all are); past the first non-zero stamp when that
        one is a simulated clock's start (within SIM_START_S of zero), else 0.
        """
        if self.zeros_before + self.zeros_after in (0, self.n):
            return None
        return self.first_nonzero + 1 if self.first_value < SIM_START_S * _NS else 0

    @property
    def dropped(self) -> int:
        """timing._zero_dropped(stamps).sum(): zero stamps among non-zero ones."""
        start = self._dropped_from
        if start is None:
            return 0
        return self.zeros_after + (self.zeros_before if start == 0 else 0)

    def drop(self, a: int, stamps: np.ndarray) -> np.ndarray:
        """timing._zero_dropped of the samples a.. (stamps (k,)): (k,) bool."""
        start = self._dropped_from
        if start is None:
            return np.zeros(stamps.size, dtype=bool)
        zero = stamps == 0
        if start > a:
            zero[: start - a] = False
        return zero


def stamp_stats(buf: SpillBuffer) -> StampStats:
    """The StampStats of a SpillBuffer's header stamps, one pass over its times."""
    s = StampStats()
    for a, times in buf.time_blocks():
        stamps = times[:, 0]
        zero = stamps == 0
        if s.first_nonzero < 0:
            nonzero = np.flatnonzero(~zero)
            if nonzero.size:
                i = int(nonzero[0])
                s.first_nonzero, s.first_value = a + i, int(stamps[i])
                s.zeros_before += i
                s.zeros_after += int(zero[i:].sum())
            else:
                s.zeros_before += int(zero.sum())
        else:
            s.zeros_after += int(zero.sum())
        if stamps.size:
            low = int(stamps.min())
            s.minimum = low if s.n == 0 else min(s.minimum, low)
        if s.first_negative < 0:
            neg = np.flatnonzero(stamps < 0)
            if neg.size:
                s.first_negative, s.negative = a + int(neg[0]), int(stamps[neg[0]])
        s.n += stamps.size
    return s


def _whole(buf: RowBuffer) -> tuple[np.ndarray, np.ndarray]:
    """(stamps, log times) of a spilled buffer, read back whole."""
    assert isinstance(buf, SpillBuffer)
    times = [t for _, t in buf.time_blocks()]
    both = np.concatenate(times) if times else np.empty((0, 2), dtype=np.int64)
    return both[:, 0], both[:, 1]


def spilled_topic_times(
    sinks: dict[Role, Sink], source: TimeSource, label: str
) -> tuple[dict[Role, TopicTime], dict[RowBuffer, StampStats]]:
    """assemble.topic_times of spilled sinks (reader.make_sinks with spill): the same rules.

    Returns:
        The rule of every role, and the StampStats of the spilled buffers that decided
        them (of header-stamped topics only; the series' checks take them over).
    """
    times: dict[str, TopicTime] = {}
    stats: dict[RowBuffer, StampStats] = {}
    for sink in sinks.values():
        buf = timed_messages(sink)
        assert isinstance(buf, SpillBuffer)
        if source is TimeSource.LOG or not sink.stamped:  # decided without the stamps
            times[sink.topic] = decide_rule(sink.topic, StampStats(), sink.stamped, source, label)
        else:
            stats[buf] = stamp_stats(buf)
            times[sink.topic] = decide_rule(sink.topic, stats[buf], True, source, label)

    def offset_ns(sink: Sink) -> int:
        return clock_offset_ns(*_whole(timed_messages(sink)))

    return on_one_clock(sinks, times, offset_ns), stats


def kept_times(
    stats: StampStats | None, time: TopicTime, a: int, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """timing.sample_times of the samples a.. (times (k, 2)): (kept (k,), their times [ns]).

    ``stats``: the series' StampStats; None under log times, which need none.
    """
    stamps, logs = times[:, 0], times[:, 1]
    if time.rule is TimeRule.LOG:
        return np.ones(logs.size, dtype=bool), logs.copy()
    assert stats is not None
    keep = ~stats.drop(a, stamps)
    return keep, stamps[keep] + time.offset_ns
