"""The desired path: exact integration, generalised arc length, holds collapsed to one point."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.control.reference import DesiredPath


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


@pytest.mark.parametrize(
    ("twist", "rho", "rate"),
    [([3.0, 4.0, 0, 1.0, 0, 0], 0.0, 5.0), ([0, 0, 0, 0, 0, 2.0], 0.5, 1.0),
     ([0.1, -0.2, 0.05, 0.3, 0.0, 0.4], 0.3, np.sqrt(0.0525 + 0.09 * 0.25))],
)  # fmt: skip
def test_progress_grows_by_the_generalised_arc_length(twist, rho, rate):
    """ds/dt = sqrt(|v|^2 + (rho |omega|)^2); rho = 0 is the distance travelled (eq. 15, D4)."""
    path = DesiredPath(np.eye(4), 0.0, rho_m=rho)
    path.advance(np.array(twist, dtype=float), 0.01)
    assert path.length == pytest.approx(rate * 0.01, rel=1e-12)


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


def test_poses_are_compared_by_position_and_rho_weighted_rotation():
    """The projections' pose metric: w_pos |dp|^2 + w_rot 2 (1 - cos theta) ~ w_rot theta^2."""
    R1 = pin.exp3(np.array([0.1, -0.2, 0.3]))
    R2 = R1 @ pin.exp3(np.array([0.0, 0.01, 0.0]))
    p = np.array([0.5, 0.5, 0.5])
    path = DesiredPath(np.vstack([np.hstack([R1, p[:, None]]), [0, 0, 0, 1]]), 0.0, 0.3)
    line = path.polyline  # the desired path's nodes, embedded with w_pos = 1, w_rot = rho^2
    d2 = line.node_dist2(p + np.array([0.003, 0, 0]), R2, 1.0, 0.09, 0)
    assert d2 == pytest.approx(0.003**2 + 0.09 * 2 * (1 - np.cos(0.01)), rel=1e-9)
    assert d2 == pytest.approx(0.003**2 + 0.09 * 0.01**2, rel=1e-4)
