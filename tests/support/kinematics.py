"""Independent kinematics for the tests: the base's exact arc and J_m by finite differences."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from coordtool.core.control.traditional import task_space_command
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.limits import LimitGuard, pinv_scale
from coordtool.core.settings import ControllerSettings


def arc(base: np.ndarray, v: float, w: float, t: float) -> np.ndarray:
    """The unicycle's exact motion over t with v, w held (eq. 7 integrated in closed form)."""
    x, y, th = base
    if abs(w * t) < 1e-9:  # the chord along the mean heading: exact to O((w t)^3)
        mid = th + 0.5 * w * t
        return np.array([x + v * t * np.cos(mid), y + v * t * np.sin(mid), th + w * t])
    r, th1 = v / w, th + w * t
    return np.array([x + r * (np.sin(th1) - np.sin(th)), y - r * (np.cos(th1) - np.cos(th)), th1])


def fd_jacobian(
    robot: MobileManipulator, base: np.ndarray, q: np.ndarray, fk=None, h: float = 1e-6
) -> np.ndarray:
    """J_m (eq. 10) by central differences of FK along each motor's motion.

    The base moves along its admissible arc (forward and backward in time), the arm by
    q +- e_i h; the angular part is the world-frame rotation vector of R(+h) R(-h)^T / 2h.

    Args:
        fk: (base, q) -> T_world_ee; robot.fk by default.
    """
    fk = robot.fk if fk is None else fk
    J = np.empty((6, robot.n_u))
    for i in range(robot.n_u):
        u = np.zeros(robot.n_u)
        u[i] = 1.0
        v, w = robot.J_bu @ u[:2]
        T_p = fk(arc(base, v, w, h), q + u[2:] * h)
        T_m = fk(arc(base, -v, -w, h), q - u[2:] * h)
        J[:3, i] = (T_p[:3, 3] - T_m[:3, 3]) / (2 * h)
        J[3:, i] = pin.log3(T_p[:3, :3] @ T_m[:3, :3].T) / (2 * h)
    return J


def pinv_command(
    robot: MobileManipulator, base: np.ndarray, q: np.ndarray, twist: np.ndarray
) -> np.ndarray:
    """The traditional command at its own reference, undamped, no secondary task.

    That is J_m^+ twist (eq. 11-12) with the J_m the kernel forms: against
    pinv(fd_jacobian) twist it checks the kernel's J_m.
    """
    settings = dataclasses.replace(ControllerSettings(), k_null=0.0, damping=0.0)
    T = robot.fk(base, q)
    u, _ = task_space_command(
        robot, settings, base, q, robot.arm(q), T[:3, 3].copy(), T[:3, :3].copy(), twist,
        LimitGuard(robot.q_min, robot.q_max, 0.0, 0.0),  # no limit terms: J_m^+ twist alone
        guard_and_scale(robot, settings)[1],
    )  # fmt: skip
    return u


def guard_and_scale(robot, settings):
    """The traditional controller's limit guard and pseudo-inverse scale for these settings."""
    guard = LimitGuard(robot.q_min, robot.q_max, settings.limit_zone, settings.k_limit)
    return guard, pinv_scale(settings.w_wheels, settings.w_joints, robot.n_joints)


def whole_body(robot: MobileManipulator, base: np.ndarray, q: np.ndarray):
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
