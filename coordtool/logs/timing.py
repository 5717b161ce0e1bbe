"""Which time a topic's samples take, header stamps or log times, decided once per topic."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Protocol

import numpy as np

from coordtool.logs.series import TimeSource

__all__ = [
    "SIM_START_S",
    "TIME_OPTION",
    "StampSummary",
    "TimeRule",
    "TopicTime",
    "align_clocks",
    "clock_offset_ns",
    "decide_rule",
    "decide_time",
    "sample_times",
]

_NS = 1_000_000_000
# A zero stamp is a time only where a simulated clock starts at 0: before the first
# non-zero stamp of its topic, when that one is within this much of zero.
SIM_START_S = 1.0


TIME_OPTION = "time_source"
"""The ReadOptions field that chooses the time rule: how messages name that choice unless
the caller labels it (ReadOptions.option_labels, e.g. the command line's --time)."""


class TimeRule(StrEnum):
    """The time a topic's samples take."""

    HEADER = "header stamps"
    LOG = "log times"


@dataclass(frozen=True, slots=True)
class TopicTime:
    """How one topic is timed.

    Attributes:
        topic: the topic.
        rule: header stamps or log times.
        reason: why, one phrase.
        dropped: samples dropped for a zero stamp among non-zero ones.
        offset_ns: added to every header stamp to put it on the log's clock (0: none).
        log_choice: how the caller chooses log times, as messages name it.
    """

    topic: str
    rule: TimeRule
    reason: str
    dropped: int = 0
    offset_ns: int = 0
    log_choice: str = f"{TIME_OPTION} log"

    @property
    def note(self) -> str:
        """One line for the user: the time, why, what was dropped or shifted."""
        line = f"time of {self.topic}: {self.rule.value} ({self.reason})"
        if self.dropped:
            line += f"; {self.dropped} message(s) stamped 0 among non-zero stamps dropped"
        if self.offset_ns:
            line += (
                f"; shifted by {self.offset_ns / _NS:+.6f} s onto the log's clock, "
                "as other topics have log times only"
            )
        return line


def _zero_dropped(stamp_ns: np.ndarray) -> np.ndarray:
    """(N,) bool: zero stamps among non-zero ones (not those where a clock starts at 0)."""
    zero = stamp_ns == 0
    if zero.all() or not zero.any():
        return np.zeros(stamp_ns.size, dtype=bool)
    first = int(np.argmax(~zero))
    if stamp_ns[first] < SIM_START_S * _NS:
        zero[:first] = False
    return zero


class StampSummary(Protocol):
    """What decides a topic's rule, of all its samples' header stamps (decide_rule)."""

    @property
    def nonzero(self) -> bool:
        """Whether some stamp is not zero."""
        ...

    @property
    def dropped(self) -> int:
        """Zero stamps among non-zero ones (not those where a clock starts at 0)."""
        ...

    @property
    def zero_minimum(self) -> bool:
        """Whether the smallest stamp of some series is zero."""
        ...


class _Stamps:
    """The StampSummary of stamp arrays held whole, each figure computed when asked."""

    __slots__ = ("series",)

    def __init__(self, series: Sequence[np.ndarray]) -> None:
        self.series = series

    @property
    def nonzero(self) -> bool:
        return any(s.any() for s in self.series)

    @property
    def dropped(self) -> int:
        return sum(int(_zero_dropped(s).sum()) for s in self.series)

    @property
    def zero_minimum(self) -> bool:
        return any(s.size and s.min() == 0 for s in self.series)


def decide_time(
    topic: str,
    stamps_ns: Sequence[np.ndarray],
    stamped: bool,
    source: TimeSource,
    label: str = TIME_OPTION,
) -> TopicTime:
    """The rule of one topic from all its samples' header stamps.

    Args:
        topic: the topic.
        stamps_ns: (N_i,) header stamps [ns] in log order, 0 where unset, of each series
            the topic feeds (the arm and the wheels of one JointState topic).
        stamped: whether the message type has a header.
        source: TimeSource.LOG forces log times; HEADER decides per topic.
        label: what chooses the time source, as messages name it (TIME_OPTION by default).
    """
    return decide_rule(topic, _Stamps(stamps_ns), stamped, source, label)


def decide_rule(
    topic: str, stamps: StampSummary, stamped: bool, source: TimeSource, label: str
) -> TopicTime:
    """decide_time of a summary of the stamps (held whole, or read back block by block)."""
    choice = f"{label} log"
    if source is TimeSource.LOG:
        return TopicTime(topic, TimeRule.LOG, f"chosen with {choice}", log_choice=choice)
    if not stamped:
        return TopicTime(topic, TimeRule.LOG, "its messages have no header", log_choice=choice)
    if not stamps.nonzero:
        return TopicTime(topic, TimeRule.LOG, "its header stamps are all zero", log_choice=choice)
    dropped = stamps.dropped
    starts = not dropped and stamps.zero_minimum
    reason = "of a clock starting at 0" if starts else "non-zero"
    return TopicTime(
        topic, TimeRule.HEADER, f"its header stamps are {reason}", dropped, log_choice=choice
    )


def sample_times(
    stamp_ns: np.ndarray, log_ns: np.ndarray, time: TopicTime
) -> tuple[np.ndarray, np.ndarray]:
    """(kept (N,) bool, (K,) times [ns] of the kept samples) under a topic's rule."""
    if time.rule is TimeRule.LOG:
        return np.ones(log_ns.size, dtype=bool), log_ns.copy()
    keep = ~_zero_dropped(stamp_ns)
    return keep, stamp_ns[keep] + time.offset_ns


def clock_offset_ns(stamp_ns: np.ndarray, log_ns: np.ndarray) -> int:
    """Median (log time - stamp) [ns] over the non-zero stamps: the stamps' clock offset."""
    ok = stamp_ns != 0
    return int(np.median(log_ns[ok] - stamp_ns[ok])) if ok.any() else 0


def align_clocks(
    times: Mapping[str, TopicTime], offset_ns: Callable[[str], int]
) -> dict[str, TopicTime]:
    """Put header-stamped topics on the log's clock when some topic has log times only.

    Header stamps and log times may come from different clocks (a simulation's, the
    robot's, the recorder's); mixed, they would shift topics against each other. Each
    header topic is then shifted by its median (log time - stamp).

    Args:
        times: the rule of every topic with samples.
        offset_ns: median (log time - stamp) [ns] of a header-stamped topic
            (clock_offset_ns), asked for only when the rules are mixed: it reads the
            topic's stamps whole.
    """
    if {t.rule for t in times.values()} != {TimeRule.HEADER, TimeRule.LOG}:
        return dict(times)
    return {
        topic: replace(t, offset_ns=offset_ns(topic)) if t.rule is TimeRule.HEADER else t
        for topic, t in times.items()
    }
