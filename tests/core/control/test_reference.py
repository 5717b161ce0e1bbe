"""The desired path: exact integration, generalised arc length, holds collapsed to one point."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.control.reference import DesiredPath, arc_length_rate, pose_embedding


def test_constant_twist_integrates_to_the_closed_form():
    T0 = np.eye(4)
    T0[:3, 3] = (1.0, 2.0, 3.0)
    path = DesiredPath(T0, 0.0, rho_m=0.3)
    twist = np.array([0.1, -0.2, 0.05, 0.0, 0.0, 0.4])
    for _ in range(500):
        path.advance(twist, 0.01)
    assert np.allclose(path.p, T0[:3, 3] + twist[:3] * 5.0)
    assert np.allclose(path.R, pin.exp3(twist[3:] * 5.0))
    assert path.length == pytest.approx(5.0 * np.sqrt(0.1**2 + 0.2**2 + 0.05**2 + (0.3 * 0.4) ** 2))


def test_arc_length_with_rho_zero_is_the_distance_travelled():
    assert arc_length_rate(np.array([3.0, 4.0, 0, 1.0, 0, 0]), 0.0) == 5.0
    assert arc_length_rate(np.array([0, 0, 0, 0, 0, 2.0]), 0.5) == 1.0


def test_a_hold_collapses_to_one_point_and_records_when_it_ends():
    path = DesiredPath(np.eye(4), 0.0, rho_m=0.3)
    move, hold = np.array([0.1, 0, 0, 0, 0, 0]), np.zeros(6)
    for _ in range(10):
        path.advance(move, 0.1)
    n = len(path)
    for _ in range(20):
        assert not path.advance(hold, 0.1)
    assert len(path) == n
    assert path.depart_time(n - 1, 0.0) == pytest.approx(3.0)
    path.advance(move, 0.1)
    assert len(path) == n + 1
    # halfway along the segment after the hold: between the hold's end and the next node
    assert path.depart_time(n - 1, 0.5) == pytest.approx(3.05)


def test_pose_embedding_weighs_position_and_rotation():
    R1 = pin.exp3(np.array([0.1, -0.2, 0.3]))
    R2 = R1 @ pin.exp3(np.array([0.0, 0.01, 0.0]))
    p = np.array([0.5, 0.5, 0.5])
    shifted = p + np.array([0.003, 0, 0])
    d2 = np.sum((pose_embedding(p, R1, 1.0, 0.09) - pose_embedding(shifted, R2, 1.0, 0.09)) ** 2)
    assert d2 == pytest.approx(0.003**2 + 0.09 * 0.01**2, rel=1e-4)
