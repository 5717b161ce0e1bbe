"""The path tracker follows the end-effector, and finds it again beyond its window."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.contour import PathTracker
from coordtool.core.control.reference import DesiredPath

STEP_M = 1e-3  # one node per millimetre along x


def _straight_path(nodes: int) -> DesiredPath:
    path = DesiredPath(np.eye(4), 0.0, rho_m=0.3, window_back=5, window_ahead=200)
    for _ in range(nodes - 1):
        path.advance(np.array([0.1, 0, 0, 0, 0, 0]), 0.01)
    return path


def _at(tracker: PathTracker, node: float, t_s: float, y_m: float = 0.0):
    return tracker.update(np.array([node * STEP_M, y_m, 0.0]), np.eye(3), t_s)


def test_the_tracker_follows_an_end_effector_back_and_forth():
    tracker = PathTracker(_straight_path(1000))
    for node in (*range(0, 600, 3), *range(600, 300, -4)):  # out, then genuinely back
        contour, s, _ = _at(tracker, node + 0.5, 10.0, y_m=0.002)
        assert contour == pytest.approx(0.002, abs=1e-9)
        assert s == pytest.approx((node + 0.5) * STEP_M, abs=1e-9)


def test_an_end_effector_beyond_the_window_is_found_at_the_path_end():
    """The followed window [k - 5, k + 200] cannot reach it; the end's window can."""
    tracker = PathTracker(_straight_path(1000))
    _at(tracker, 0.0, 0.0)
    contour, s, lag = _at(tracker, 990.0, 9.9)
    assert contour < 1e-9 and s == pytest.approx(0.99)
    assert lag == pytest.approx(0.0, abs=1e-6)


def test_an_end_effector_back_at_the_front_is_found_there():
    """After going back 500 nodes, it reappears next to the furthest point reached."""
    tracker = PathTracker(_straight_path(2000))
    for node in (*range(0, 800, 4), *range(800, 300, -5)):
        _at(tracker, node, 10.0)
    contour, s, _ = _at(tracker, 805.0, 10.0)
    assert contour < 1e-9 and s == pytest.approx(0.805)
