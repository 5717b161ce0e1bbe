"""Eq. 11-12: the traditional command against the same laws written in numpy."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.core.control.traditional import task_space_command
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.settings import ControllerSettings
from tests.core.control.laws import eq_11, rotation


def _whole_body(robot: MobileManipulator, base: np.ndarray, q: np.ndarray):
    """T_world_ee and J_m = [J_b J_b^adm J_b^u, R J_a] (eq. 3, 7, 9, 10) in numpy."""
    c, s = np.cos(base[2]), np.sin(base[2])
    T_world_base = np.array([[c, -s, 0, base[0]], [s, c, 0, base[1]], [0, 0, 1, 0], [0, 0, 0, 1]])
    T_world_arm = T_world_base @ robot.T_base_arm
    arm = robot.arm(q)
    T = T_world_arm @ arm.T_arm_ee
    dx, dy = T[0, 3] - base[0], T[1, 3] - base[1]
    J_b = np.zeros((6, 3))  # eq. 3: d(ee twist)/d(x_b, y_b, theta_b)
    J_b[0, 0] = J_b[1, 1] = J_b[5, 2] = 1.0
    J_b[0, 2], J_b[1, 2] = -dy, dx
    J_adm = np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])  # eq. 7 ([cos; sin], deviation D2)
    R = T_world_arm[:3, :3]
    J = np.hstack([J_b @ J_adm @ robot.J_bu, np.vstack([R @ arm.J_a[:3], R @ arm.J_a[3:]])])
    return T, J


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
        p_d, R_d, twist = rng.normal(size=3), rotation(rng), rng.normal(size=6)
        u, T = task_space_command(robot, settings, base, q, robot.arm(q), p_d, R_d, twist)
        T_np, J = _whole_body(robot, base, q)
        assert np.allclose(T, T_np, atol=1e-12)
        xdot = twist + settings.k_r * np.concatenate(
            (p_d - T_np[:3, 3], pin.log3(R_d @ T_np[:3, :3].T))
        )
        u0 = np.zeros(robot.n_u)
        u0[2:] = settings.k_null * _fd_manipulability_gradient(robot, q)
        assert np.allclose(u, eq_11(J, xdot, u0, settings.damping), atol=1e-6)
