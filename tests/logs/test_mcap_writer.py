"""The MCAP writer's chunk layout: steps merged by time, windows found by search."""

from __future__ import annotations

import bisect

import numpy as np
import pytest

from coordtool.logs.mcap_writer import _first_at, _merge, _Payload
from coordtool.logs.step_records import step_records


@pytest.mark.parametrize("seed", range(6))
def test_merge_lays_out_every_step_by_time_then_source(seed: int) -> None:
    """Against a message-by-message layout of the same parts, sorted one step at a time."""
    rng = np.random.default_rng(seed)
    parts = []
    for source in range(4):
        k = int(rng.integers(1, 40))
        t = np.sort(rng.choice(np.arange(0, 60, 1 + source % 3), size=k))  # ties too
        widths = rng.integers(3, 12, size=2)
        records = [rng.integers(0, 256, (k, int(w)), dtype=np.uint8) for w in widths]
        present = [None, rng.random(k) < 0.6] if seed % 2 else [None, None]
        parts.append((source, step_records(t, [10 + source, 20 + source], records, present)))
    payloads = _Payload()
    payloads.take(3)  # a buffer too short, grown
    payload, ids, times, offsets = _merge(parts, payloads)
    steps = []  # (source > 0, time, source, index): the order; the step's messages
    for source, p in parts:
        at = 0
        for i in range(p.t_ns.size):
            messages = []
            for c in range(p.channel_ids.size):
                if p.present[i, c]:
                    n = int(np.diff(np.append(p.offsets[i], p.step_bytes[i]))[c])
                    messages.append((int(p.channel_ids[c]), p.blob[at : at + n].tobytes()))
                    at += n
            steps.append(((source > 0, int(p.t_ns[i]), source, i), int(p.t_ns[i]), messages))
    steps.sort(key=lambda s: s[0])
    expected, index = b"", []
    for _, t, messages in steps:
        for channel, data in messages:
            index.append((channel, t, len(expected)))
            expected += data
    assert bytes(payload) == expected
    got = list(zip(ids.tolist(), times.tolist(), offsets.tolist(), strict=True))
    assert got == index  # in payload order


class _Times:
    def __init__(self, t: np.ndarray) -> None:
        self.t, self.steps = t, t.size

    def t_ns(self, a: int, b: int) -> np.ndarray:
        return self.t[a:b]


@pytest.mark.parametrize("span", [1, 2, 5, 1000])
def test_first_at_is_the_bisection(span: int) -> None:
    rng = np.random.default_rng(span)
    t = np.cumsum(rng.choice([0, 0, 1, 10], size=200))  # repeated times too
    source = _Times(t)
    for c in range(0, 201, 7):
        for end in (-1, 0, 5, int(t[min(c, 199)]) + 1, int(t[-1]), int(t[-1]) + 1):
            assert _first_at(source, c, end, span) == bisect.bisect_left(t, end, lo=c)
