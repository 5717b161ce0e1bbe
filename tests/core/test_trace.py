"""The trace row's poses and errors (TraceRecorder.record_pose) against Pinocchio and numpy."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.trace import TraceRecorder


def _rotation(rng: np.random.Generator, angle: float | None = None) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return pin.exp3(axis * (rng.uniform(0, np.pi) if angle is None else angle))


def _row(T: np.ndarray, p_ref: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    rec = TraceRecorder(1, 7)
    return rec.record_pose(1.5, T, p_ref, np.ascontiguousarray(R_ref), *range(6)).copy()


def test_recorded_angles_are_pinocchios_including_roll_at_pi():
    """The default end-effector starts at roll = -pi: a 2 pi jump there would be a defect."""
    rng = np.random.default_rng(0)
    cases = [_rotation(rng) for _ in range(300)]
    for r in (np.pi, -np.pi, np.nextafter(np.pi, 0)):
        for p in (0.0, -0.158, 1.2, -np.pi / 2, np.pi / 2):
            for y in (0.0, 0.3, -2.0, np.pi):
                cases.append(pin.rpy.rpyToMatrix(r, p, y))
    for R in cases:
        T = np.eye(4)
        T[:3, :3] = R
        row = _row(T, np.zeros(3), R)
        expected = np.asarray(pin.rpy.matrixToRpy(R))
        assert np.abs(row[4:7] - expected).max() < 1e-12
        assert np.abs(row[10:13] - expected).max() < 1e-12


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 1e-3, 0.7, 3.0, np.pi - 1e-4, np.pi - 1e-9])
def test_rotation_error_is_the_angle_of_log3(angle):
    rng = np.random.default_rng(1)
    for _ in range(30):
        R_ref = _rotation(rng)
        R = _rotation(rng, angle).T @ R_ref  # R_ref R^T has this angle
        T = np.eye(4)
        T[:3, :3] = R
        row = _row(T, np.ones(3), R_ref)
        assert row[15] == pytest.approx(np.linalg.norm(pin.log3(R_ref @ R.T)), abs=1e-9)
        assert row[15] == pytest.approx(angle, abs=1e-7)


def test_recorded_errors_and_scalars():
    rng = np.random.default_rng(2)
    T = np.eye(4)
    T[:3, :3] = _rotation(rng)
    T[:3, 3] = rng.normal(size=3)
    p_ref, R_ref = rng.normal(size=3), _rotation(rng)
    row = _row(T, p_ref, R_ref)
    assert row[0] == 1.5 and list(row[16:]) == [0, 1, 2, 3, 4, 5]
    assert row[13] == pytest.approx(np.linalg.norm(p_ref - T[:3, 3]))
    yaw = pin.rpy.matrixToRpy(R_ref)[2] - pin.rpy.matrixToRpy(T[:3, :3])[2]
    assert row[14] == pytest.approx((yaw + np.pi) % (2 * np.pi) - np.pi)


def test_a_time_based_row_has_no_perceptive_references():
    row = TraceRecorder(1, 7).record_pose(0.0, np.eye(4), np.zeros(3), np.eye(3), 0.0, 0.0, 0.0)
    assert np.isnan(row[19:]).all()
