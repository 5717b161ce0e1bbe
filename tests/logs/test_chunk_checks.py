"""The chunk kernels behind the MCAP writer (merge, message indexes) refuse wrong arrays."""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest

from coordtool.logs.mcap_records import BulkMcapWriter
from coordtool.logs.mcap_writer import _merge, _Payload
from coordtool.logs.step_records import StepRecords, step_records


def _part(k: int = 4) -> StepRecords:
    """k steps of two messages (7 and 5 bytes), the second absent at odd steps."""
    records = [np.full((k, 7), 1, np.uint8), np.full((k, 5), 2, np.uint8)]
    return step_records(np.arange(k) * 10, [3, 4], records, [None, np.arange(k) % 2 == 0])


def _with(**changes: np.ndarray) -> StepRecords:
    return dataclasses.replace(_part(), **changes)


# each part given to the merge beside a good one, and the message it must give
CASES = {
    "blob short": (_with(blob=np.zeros(3, np.uint8)), r"blobs\[1\] has 3 values; expected 38"),
    "step_bytes short": (
        _with(step_bytes=np.array([12, 7, 12])),
        r"t_ns\[1\] has 4 values; expected 3",
    ),
    "step_bytes negative": (
        _with(step_bytes=np.array([12, -7, 12, 21])),
        r"step_bytes\[1\]\[1\] < 0",
    ),
    "t_ns short": (_with(t_ns=np.arange(3)), r"t_ns\[1\] has 3 values; expected 4"),
    "present of other channels": (
        _with(present=np.ones((4, 3), bool)),
        r"present\[1\] has shape \(4, 3\); expected \(4, 2\)",
    ),
    "offsets of other steps": (
        _with(offsets=np.zeros((5, 2), np.int64)),
        r"offsets\[1\] has shape \(5, 2\); expected \(4, 2\)",
    ),
    "offset past its step": (
        _with(offsets=np.array([[0, 7], [0, 7], [0, 12], [0, 7]])),
        r"offsets\[1\] = 12 outside step 2 of 12 bytes",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_merge_refuses_a_wrong_part(case: str) -> None:
    part, message = CASES[case]
    with pytest.raises(ValueError, match=message):
        _merge([(1, _part()), (2, part)], _Payload())


def test_a_good_part_is_merged() -> None:
    """The cases' good part beside itself: every message, each step's bytes once."""
    payload, ids, times, offsets = _merge([(1, _part()), (2, _part())], _Payload())
    assert payload.size == 2 * 38
    # in payload order: at each time the first part's step, then the second's
    assert ids.tolist() == [3, 4, 3, 4, 3, 3, 3, 4, 3, 4, 3, 3]
    assert times.tolist() == [0, 0, 0, 0, 10, 10, 20, 20, 20, 20, 30, 30]
    assert offsets.tolist() == [0, 7, 12, 19, 24, 31, 38, 45, 50, 57, 62, 69]


@pytest.mark.parametrize(
    ("ids", "times", "message"),
    [
        ([1, 1, 2], [5, 6], "log_times has 2 values; expected 3"),
        ([1, 70_000, 2], [5, 6, 7], "channel 70000; expected 0..65535"),
    ],
)
def test_the_message_indexes_refuse_wrong_messages(ids, times, message) -> None:
    """The chunk's index kernel behind BulkMcapWriter (its records written with the chunk)."""
    writer = BulkMcapWriter(io.BytesIO(), profile="ros2", library="test")
    with pytest.raises(ValueError, match=message):
        writer.write_chunk(
            np.zeros(30, np.uint8), np.array(ids), np.array(times), np.array([0, 10, 20])
        )
