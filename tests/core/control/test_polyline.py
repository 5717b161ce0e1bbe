"""Eq. 15's projection onto the piecewise-linear plan against brute force, and its window."""

from __future__ import annotations

import numpy as np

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
