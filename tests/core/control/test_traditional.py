"""Eq. 11-12: the traditional command against the same laws written in numpy."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.core.control.traditional import task_space_command
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.limits import LimitGuard
from coordtool.core.settings import ControllerSettings
from tests.core.control.laws import eq_11, rotation
from tests.support.kinematics import guard_and_scale, whole_body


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
        u, T = task_space_command(
            robot, settings, base, q, robot.arm(q), p_d, R_d, twist,
            LimitGuard(robot.q_min, robot.q_max, 0.0, 0.0),  # eq. 11-12 alone: no limit terms
            guard_and_scale(robot, settings)[1],
        )  # fmt: skip
        T_np, J = whole_body(robot, base, q)
        assert np.allclose(T, T_np, atol=1e-12)
        xdot = twist + settings.k_r * np.concatenate(
            (p_d - T_np[:3, 3], pin.log3(R_d @ T_np[:3, :3].T))
        )
        u0 = np.zeros(robot.n_u)
        u0[2:] = settings.k_null * _fd_manipulability_gradient(robot, q)
        assert np.allclose(u, eq_11(J, xdot, u0, settings.damping), atol=1e-6)
