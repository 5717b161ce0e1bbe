"""The compiled control laws against numpy and Pinocchio, computed independently."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.kinematics import MobileManipulator
from coordtool.core.settings import ControllerSettings
from coordtool.kernels.control import (
    manipulability_gradient_of,
    perceptive_command,
    record_row,
    resolve_task,
    task_space_command,
)


def _rotation(rng: np.random.Generator, angle: float | None = None) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return pin.exp3(axis * (rng.uniform(0, np.pi) if angle is None else angle))


def _row(T: np.ndarray, p_ref: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    row = np.zeros(22)
    record_row(row, 1.5, np.ascontiguousarray(T), p_ref, np.ascontiguousarray(R_ref), *range(6))
    return row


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


def _eq_11(J: np.ndarray, xdot: np.ndarray, u0: np.ndarray, damping: float) -> np.ndarray:
    """u = J^+ xdot + (I - J^+ J) u0 with numpy's SVD pseudo-inverse (damped: closed form)."""
    if damping == 0.0:
        P = np.linalg.pinv(J)
    else:
        P = J.T @ np.linalg.inv(J @ J.T + damping**2 * np.eye(6))
    return P @ xdot + (np.eye(J.shape[1]) - P @ J) @ u0


@pytest.mark.parametrize("damping", [0.0, 1e-3, 0.05])
@pytest.mark.parametrize("rank", [6, 5, 3])
def test_resolve_matches_the_pseudo_inverse_also_at_a_singularity(damping, rank):
    rng = np.random.default_rng(rank)
    for _ in range(20):
        J = rng.normal(size=(6, rank)) @ rng.normal(size=(rank, 9))
        xdot, u0 = rng.normal(size=6), rng.normal(size=9)
        u = np.empty(9)
        resolve_task(u, J, xdot, u0, damping)
        assert np.allclose(u, _eq_11(J, xdot, u0, damping), atol=1e-8)


def _fd_manipulability_gradient(robot: MobileManipulator, q: np.ndarray) -> np.ndarray:
    def w(qq):
        J = robot.arm(qq).J_a
        return np.sqrt(np.linalg.det(J @ J.T))

    h = 1e-6
    return np.array([(w(q + h * e) - w(q - h * e)) / (2 * h) for e in np.eye(q.size)])


def test_task_space_command_is_eq_11_12_in_numpy(robot):
    settings = ControllerSettings()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = robot.home + 0.3 * rng.normal(size=robot.n_joints)
        base = rng.normal(size=3)
        arm = robot.arm(q)
        p_d, R_d, twist = rng.normal(size=3), _rotation(rng), rng.normal(size=6)
        u, T = np.empty(robot.n_u), np.empty((4, 4))
        task_space_command(
            u, T, arm.J_a, arm.T_arm_ee, base, robot.T_base_arm, p_d, R_d, twist,
            settings.k_r, settings.k_null, settings.damping, robot.half_r, robot.r_over_w,
            np.zeros(robot.n_joints), np.ones(robot.n_u),
        )  # fmt: skip
        T_np, J = robot.whole_body(base, q)
        assert np.allclose(T, T_np, atol=1e-12)
        xdot = twist + settings.k_r * np.concatenate(
            (p_d - T_np[:3, 3], pin.log3(R_d @ T_np[:3, :3].T))
        )
        u0 = np.zeros(robot.n_u)
        u0[2:] = settings.k_null * _fd_manipulability_gradient(robot, q)
        assert np.allclose(u, _eq_11(J, xdot, u0, settings.damping), atol=1e-6)


def test_manipulability_gradient_is_zero_at_a_singularity():
    J = np.zeros((6, 7))
    J[:5, :5] = np.eye(5)
    grad = np.ones(7)
    assert manipulability_gradient_of(J, grad) == 0.0
    assert not grad.any()


def _eq_16(plan, desired, s_b, s_a, s_prev, dt, arm, q, meas_base, d_b, robot, st, world):
    """Eq. 16 in numpy, from the plan point and the desired pose at s*."""
    s_star = min(s_b, s_a)
    ref = plan.at(s_star)
    sigma = 0.0 if ref.sdot <= 0 else min(1.0, max(0.0, (s_star - s_prev) / (dt * ref.sdot)))
    ff_b = sigma if s_b > s_star + st.lead_tol_m else 1.0
    ff_a = sigma if s_a > s_star + st.lead_tol_m else 1.0
    p_ref, R_ref = desired.pose_at(ref.k, ref.alpha)
    T_wa = robot.world_arm(meas_base)
    if world:
        p_a, R_a = T_wa[:3, :3].T @ (p_ref - T_wa[:3, 3]), T_wa[:3, :3].T @ R_ref
    else:
        p_a, R_a = ref.p_a, ref.R_a
    u = np.empty(robot.n_u)
    e_b = ref.r_b - np.array([d_b, meas_base[2]])
    u[:2] = robot.J_bu_inv @ (ff_b * ref.rdot_b + st.k_b * e_b)
    T_a = arm.T_arm_ee
    xdot = ff_a * ref.twist_a + st.k_a * np.concatenate(
        (p_a - T_a[:3, 3], pin.log3(R_a @ T_a[:3, :3].T))
    )
    u0 = ff_a * ref.u_a + st.k_posture * (ref.q_a - q)  # the plan's posture, in the null space
    u[2:] = _eq_11(arm.J_a, xdot, u0, st.damping)
    return u, T_wa @ T_a, p_ref, R_ref, s_star


@pytest.mark.parametrize("world", [False, True])
def test_perceptive_command_is_eq_16_in_numpy(robot, world):
    from coordtool.core.control.plan import MotionPlan
    from coordtool.core.state import Measurement

    st = ControllerSettings()
    rng = np.random.default_rng(4)
    plan = MotionPlan(robot, st, Measurement(np.zeros(3), 0.0, robot.home.copy()), 0.0)
    for _ in range(60):
        plan.extend(np.array([0.05, 0.02, 0.0, 0.0, 0.0, 0.1]), 0.01)
    length = plan.desired.length
    for _ in range(30):
        s_b, s_a = rng.uniform(0, length, size=2)
        s_prev = min(s_b, s_a) - rng.uniform(0, 0.002)
        q = robot.home + 0.05 * rng.normal(size=robot.n_joints)
        base, d_b = 0.01 * rng.normal(size=3), rng.uniform(0, 0.05)
        arm = robot.arm(q)
        u, T = np.empty(robot.n_u), np.empty((4, 4))
        p_ref, R_ref = np.empty(3), np.empty((3, 3))
        s_star = perceptive_command(
            u, T, p_ref, R_ref, plan.table, plan.desired, s_b, s_a, s_prev, 0.01, arm.J_a,
            arm.T_arm_ee, q, base, d_b, robot.T_base_arm, robot.J_bu_inv, st.k_b, st.k_a,
            st.k_posture, st.damping, st.lead_tol_m, world, np.zeros(robot.n_joints),
            np.ones(robot.n_joints),
        )  # fmt: skip
        expected = _eq_16(
            plan, plan.desired, s_b, s_a, s_prev, 0.01, arm, q, base, d_b, robot, st, world
        )
        for got, want in zip((u, T, p_ref, R_ref, s_star), expected, strict=True):
            assert np.allclose(got, want, atol=1e-9)
