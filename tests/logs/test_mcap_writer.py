"""The MCAP writer's chunk layout: steps merged by strided copies, windows found by search."""

from __future__ import annotations

import bisect

import numpy as np
import pytest

from coordtool.logs.mcap_writer import _first_at, _place


@pytest.mark.parametrize("seed", range(6))
def test_place_copies_every_step_where_it_goes(seed: int) -> None:
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 60))
    sizes = rng.choice([5, 5, 5, 9], size=k) if seed % 2 else np.full(k, 7)
    gaps = rng.choice([0, 3, 3, 3, 11], size=k)  # other sources' steps in between
    placed = np.cumsum(gaps + sizes) - sizes
    blob = rng.integers(0, 256, size=int(sizes.sum()), dtype=np.uint8)
    payload = np.zeros(int(placed[-1] + sizes[-1]), dtype=np.uint8)
    _place(payload, blob, sizes, placed)
    expected = np.zeros_like(payload)
    src = 0
    for at, n in zip(placed.tolist(), sizes.tolist(), strict=True):
        expected[at : at + n] = blob[src : src + n]
        src += n
    np.testing.assert_array_equal(payload, expected)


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
