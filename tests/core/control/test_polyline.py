"""Eq. 15's projection onto the piecewise-linear plan against brute force, its window, release."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from coordtool.core.control.polyline import Polyline, RowTable


def _brute_force(S, Y, y, n_sub=2000):
    best = (np.inf, 0.0)
    for k in range(len(S) - 1):
        a = np.linspace(0, 1, n_sub)
        pts = Y[k] + a[:, None] * (Y[k + 1] - Y[k])
        d = np.sum((pts - y) ** 2, axis=1)
        j = int(np.argmin(d))
        if d[j] < best[0]:
            best = (d[j], S[k] + a[j] * (S[k + 1] - S[k]))
    return best


def test_projection_onto_segments_matches_dense_sampling():
    rng = np.random.default_rng(0)
    Y = np.cumsum(rng.normal(size=(30, 3)), axis=0)
    S = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))))
    line = Polyline(3, window_back=100, window_ahead=100)
    for s, y in zip(S, Y, strict=True):
        line.append(s, y)
    for _ in range(40):
        y = Y[rng.integers(30)] + rng.normal(size=3) * 0.5
        proj = line.project(y, 0)
        d2, s = _brute_force(S, Y, y)
        assert proj.dist2 <= d2 + 1e-9
        assert abs(proj.s - s) < 2e-3 * (S[-1] / 30) + 1e-9 or abs(proj.dist2 - d2) < 1e-6


def test_window_keeps_a_self_crossing_path_on_its_own_part():
    """A figure-eight passes (0, 0) twice; near the second pass, s must not jump back."""
    t = np.linspace(0, 2 * np.pi, 401)
    Y = np.stack([np.sin(t), np.sin(t) * np.cos(t)], axis=1)
    S = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))))
    line = Polyline(2, window_back=5, window_ahead=20)
    for s, y in zip(S, Y, strict=True):
        line.append(s, y)
    k = 0
    s_prev = 0.0
    for i in range(0, 400, 3):
        proj = line.project(Y[i] + 1e-4, k)
        k = proj.k
        assert proj.s >= s_prev - 1e-3
        assert abs(proj.s - S[i]) < 0.05
        s_prev = proj.s


def test_ties_prefer_the_furthest_point():
    """A subsystem kept still over a stretch of s does not hold the other back."""
    line = Polyline(1, 50, 50)
    for s, y in ((0.0, 0.0), (1.0, 1.0), (2.0, 1.0), (3.0, 1.0), (4.0, 2.0)):
        line.append(s, np.array([y]))
    assert line.project(np.array([1.0]), 0).s == 3.0


def test_locate_and_growth():
    line = Polyline(1, 5, 5)
    for i in range(5000):  # beyond the initial capacity
        line.append(float(i), np.array([2.0 * i]))
    assert line.locate(10.25) == (10, 0.25)
    assert line.locate(-1.0) == (0, 0.0)
    assert line.locate(1e9) == (4998, 1.0)
    g = RowTable(2)
    for i in range(10):
        g.append(np.array([i, -i], dtype=float))
    assert g.view.shape == (10, 2) and g.view[-1, 1] == -9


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


def test_rows_keep_their_global_index_and_released_blocks_are_freed():
    table = RowTable(3)
    for k in range(10_000):
        table.append(np.array([k, 2.0 * k, -k], dtype=float))
        table.release_before(k - 5)  # a user that looks at most 5 rows back
        for j in range(max(0, k - 5), k + 1):
            assert table.row(j)[0] == j
    assert len(table) == 10_000
    assert table.capacity <= 2048  # one or two blocks, not the session
    assert table.start > 8_000
    assert table.view[0, 0] == table.start and table.last[1] == 2.0 * 9_999
    with pytest.raises(IndexError, match="kept rows are"):
        table.row(table.start - 1)


def test_rows_accumulate_when_nothing_is_released():
    table = RowTable(1)
    first = None
    for k in range(5000):
        table.append(np.array([float(k)]))
        if k == 0:
            first = table.row(0)
    assert table.start == 0 and table.capacity >= 5000
    assert np.array_equal(table.view[:, 0], np.arange(5000.0))
    assert first is not None and first[0] == 0.0  # a row is never moved


def test_a_segment_across_two_blocks_is_projected_on():
    """Node 1024 starts a new block: segment 1023 -> 1024 joins the two (its vector too)."""
    line = Polyline(12, 50, 400)
    rng = np.random.default_rng(3)
    Y = np.cumsum(rng.normal(scale=0.01, size=(1100, 12)), axis=0)
    S = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))])
    for s, y in zip(S, Y, strict=True):
        line.append(float(s), np.ascontiguousarray(y))
    y = 0.6 * Y[1023] + 0.4 * Y[1024] + 1e-4 * rng.normal(size=12)
    proj = line.project(y, 1000)
    d2, s = _brute_force(S[1000:1100], Y[1000:1100], y)
    assert proj.k == 1023
    assert proj.s == pytest.approx(s, abs=1e-3 * (S[1024] - S[1023]))
    assert proj.dist2 <= d2 == pytest.approx(proj.dist2, rel=1e-3)  # sampled: never closer


def test_a_node_holds_its_progress_coordinates_and_segment_length():
    """s, y (width) and |d|^2, 1/|d|^2 a node: the segment's vector is not held."""
    width, nodes = 12, 8 * 1024
    tracemalloc.start()
    try:
        line = Polyline(width, 50, 400)
        y = np.zeros(width)
        for k in range(nodes):
            y[0] = k
            line.append(float(k), y)
        held, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(line) == nodes
    assert held < 1.05 * (1 + width + 2) * 8 * nodes  # with d held: (1 + 2 width + 2) floats
