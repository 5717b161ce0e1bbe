"""Releasing nodes behind the window changes no projection and bounds the memory."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.polyline import Polyline


def test_release_behind_the_window_gives_the_same_projections():
    rng = np.random.default_rng(0)
    Y = np.cumsum(rng.normal(size=(20_000, 12)) * 0.01, axis=0)
    S = np.cumsum(rng.uniform(0.001, 0.01, size=20_000))
    kept, released = Polyline(12, 5, 50), Polyline(12, 5, 50)
    k_kept = k_released = 0
    for i, (s, y) in enumerate(zip(S, Y, strict=True)):
        kept.append(s, y)
        released.append(s, y)
        if i < 3:
            continue
        target = Y[i - 2] + 0.003 * rng.normal(size=12)
        a, b = kept.project(target, k_kept), released.project(target, k_released)
        assert (a.k, a.alpha, a.s, a.dist2) == (b.k, b.alpha, b.s, b.dist2)
        assert kept.locate(a.s) == released.locate(b.s)
        k_kept, k_released = a.k, b.k
        released.release_before(b.k - released.window_back - 1)
    assert kept.capacity >= 20_000
    assert released.capacity <= 2048  # a block or two
    assert released.start > 19_000


def test_a_window_reaching_back_before_the_released_nodes_starts_at_the_first_kept():
    line = Polyline(1, 5, 200)
    for i in range(5000):
        line.append(float(i), np.array([float(i)]))
    line.release_before(3000)
    assert line.start == 2048  # whole blocks of 1024 are freed
    walked_back = line.project(np.array([100.0]), 2050)  # its window reaches 2045: gone
    assert walked_back.k == 2048 and walked_back.s == 2048.0
    far_back = line.project(np.array([100.0]), 1000)  # its whole window is released
    assert far_back.k == 2048 and far_back.s == 2048.0
    assert line.locate(10.0) == (2048, 0.0)
