"""The time rule per topic: header stamps unless all zero, zero stamps among others dropped."""

from __future__ import annotations

import numpy as np

from coordtool.logs import TimeSource
from coordtool.logs.timing import TimeRule, TopicTime, align_clocks, decide_time, sample_times

NS = 1_000_000_000


def _stamps(*t_s: float) -> np.ndarray:
    return np.array([round(t * NS) for t in t_s], dtype=np.int64)


def test_all_zero_stamps_take_log_times():
    rule = decide_time("/a", (np.zeros(5, np.int64),), True, TimeSource.HEADER)
    assert rule.rule is TimeRule.LOG and rule.reason == "its header stamps are all zero"
    keep, t = sample_times(np.zeros(3, np.int64), _stamps(5, 6, 7), rule)
    assert keep.all() and t.tolist() == _stamps(5, 6, 7).tolist()


def test_one_zero_among_stamps_is_dropped_not_timed_by_the_log():
    stamps = _stamps(100.0, 100.01, 0.0, 100.03)
    rule = decide_time("/a", (stamps,), True, TimeSource.HEADER)
    assert rule.rule is TimeRule.HEADER and rule.dropped == 1
    keep, t = sample_times(stamps, stamps + 5, rule)
    assert keep.tolist() == [True, True, False, True]
    assert t.tolist() == _stamps(100.0, 100.01, 100.03).tolist()
    assert "1 message(s) stamped 0 among non-zero stamps dropped" in rule.note


def test_a_clock_starting_at_zero_keeps_its_first_stamp():
    stamps = _stamps(0.0, 0.01, 0.02)
    rule = decide_time("/a", (stamps,), True, TimeSource.HEADER)
    assert rule.dropped == 0 and "clock starting at 0" in rule.reason
    keep, t = sample_times(stamps, stamps + 7, rule)
    assert keep.all() and t.tolist() == stamps.tolist()
    # but not where the stamps go on far from zero: that zero is a glitch
    far = _stamps(0.0, 50.0, 50.01)
    assert decide_time("/a", (far,), True, TimeSource.HEADER).dropped == 1


def test_dropped_counts_add_over_the_series_of_a_topic():
    arm, wheels = _stamps(1.0, 0.0, 1.2), _stamps(1.0, 1.1, 0.0, 1.3)
    assert decide_time("/j", (arm, wheels), True, TimeSource.HEADER).dropped == 2


def test_no_header_and_forced_log_time():
    assert decide_time("/t", (_stamps(1.0),), False, TimeSource.HEADER).rule is TimeRule.LOG
    forced = decide_time("/t", (_stamps(1.0),), True, TimeSource.LOG)
    # named by the ReadOptions field, or as the caller labels it (the CLI: its flag)
    assert forced.rule is TimeRule.LOG and forced.reason == "chosen with time_source log"
    flagged = decide_time("/t", (_stamps(1.0),), True, TimeSource.LOG, "--time")
    assert flagged.reason == "chosen with --time log" and flagged.log_choice == "--time log"
    assert decide_time("/t", (_stamps(1.0),), True, TimeSource.HEADER, "--time").log_choice == (
        "--time log"
    )  # the hint of a stamp error (logs.validate) under header stamps


def test_mixed_rules_put_header_topics_on_the_log_clock():
    times = {
        "/twist": TopicTime("/twist", TimeRule.LOG, "no header"),
        "/joints": TopicTime("/joints", TimeRule.HEADER, "stamped"),
    }
    asked: list[str] = []

    def offset_ns(topic: str) -> int:
        asked.append(topic)
        return 123

    aligned = align_clocks(times, offset_ns)
    assert asked == ["/joints"]  # the header-stamped topic's offset alone
    assert aligned["/joints"].offset_ns == 123 and aligned["/twist"].offset_ns == 0
    _, t = sample_times(_stamps(1.0, 2.0), _stamps(9.0, 9.5), aligned["/joints"])
    assert t.tolist() == (_stamps(1.0, 2.0) + 123).tolist()
    # one rule for all: nothing moves
    same = {"/joints": times["/joints"]}
    assert align_clocks(same, offset_ns)["/joints"].offset_ns == 0
    assert asked == ["/joints"]  # not asked for: its stamps are not read
