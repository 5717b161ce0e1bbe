"""StampStats: the zero-stamp rule of a spilled topic, against timing's on the whole array."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coordtool.logs import row_files
from coordtool.logs.row_files import SpillBuffer
from coordtool.logs.stream_times import stamp_stats
from coordtool.logs.timing import SIM_START_S, _zero_dropped

_NS = 1_000_000_000


def _cases() -> list[np.ndarray]:
    """Stamps [ns] with zeros before, among and after the first non-zero one, of each clock."""
    rng = np.random.default_rng(7)
    start, late = int(0.01 * _NS), int(5 * SIM_START_S * _NS)  # a sim's start; a wall clock's
    cases = [
        np.zeros(0, np.int64),
        np.zeros(9, np.int64),
        np.arange(1, 20, dtype=np.int64) * start,
        np.array([0, 0, start, 0, 2 * start, 0], np.int64),
        np.array([0, 0, late, 0, late + 1, 0], np.int64),
        np.array([start, 0, 0], np.int64),
        np.array([late, 0, 0], np.int64),
        np.array([0] * 15 + [int(SIM_START_S * _NS)] + [0] * 3, np.int64),  # just not a start
    ]
    for first in (start, late):
        for _ in range(20):
            stamps = first + np.arange(40, dtype=np.int64) * start
            stamps[rng.random(40) < rng.random()] = 0
            cases.append(stamps)
    return cases


@pytest.mark.parametrize("stamps", _cases())
def test_dropped_and_drop_are_timing_s_rule_block_by_block(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, stamps: np.ndarray
) -> None:
    monkeypatch.setattr(row_files, "FILE_BLOCK_ROWS", 7)  # rule decided across blocks
    buf = SpillBuffer(tmp_path / "t.rows", 1)
    for t in stamps:
        buf.next_row(int(t), int(t) + 1)
    stats = stamp_stats(buf)
    want = _zero_dropped(stamps)
    assert stats.dropped == int(want.sum())
    got = [stats.drop(a, times[:, 0]) for a, times in buf.time_blocks()]
    np.testing.assert_array_equal(np.concatenate([np.zeros(0, bool), *got]), want)
