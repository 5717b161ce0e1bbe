"""The traditional time-based task-space controller (eq. 11-12)."""

from __future__ import annotations

import numpy as np

from coordtool.core.control.base import ControlOutput
from coordtool.core.control.reference import desired_path_from
from coordtool.core.kinematics import ArmKinematics, MobileManipulator
from coordtool.core.limits import LimitGuard, pinv_scale
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement
from coordtool.kernels.control import task_space_command as task_space_command_kernel

__all__ = ["TraditionalController", "task_space_command"]


def task_space_command(
    robot: MobileManipulator,
    settings: ControllerSettings,
    base: np.ndarray,
    q: np.ndarray,
    arm: ArmKinematics,
    p_d: np.ndarray,
    R_d: np.ndarray,
    twist_d: np.ndarray,
    guard: LimitGuard,
    scale: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """u = J_m^+ (rdot_d + K_r (r_d - r)) + (I - J_m^+ J_m) u0 (eq. 11-12).

    The pose error is [p_d - p; log(R_d R^T)] (world-aligned) and u0 moves the arm along
    the gradient of its manipulability, scaled by settings.k_null, and out of the joint
    limit zones (guard.push). J_m^+ is weighted by W = diag(scale)^-2 (w_wheels,
    w_joints); the joints' speeds towards their limits are then damped (guard.damp).

    Args:
        base: (3,) base pose (x_b, y_b, theta_b); q: (n,) joints.
        arm: robot.arm(q), computed once by the caller.
        p_d, R_d: desired end-effector position (3,) and orientation (3, 3), world.
        twist_d: (6,) desired end-effector twist, world-aligned.

    Returns:
        ((2+n,) motor velocities [u_l, u_r, u_1..u_n], (4, 4) T_world_ee at the state).
    """
    u = np.empty(robot.n_u)
    T = np.empty((4, 4))
    task_space_command_kernel(
        u,
        T,
        arm.J_a,
        arm.T_arm_ee,
        base,
        robot.T_base_arm,
        p_d,
        R_d,
        twist_d,
        settings.k_r,
        settings.k_null,
        settings.damping,
        robot.half_r,
        robot.r_over_w,
        guard.push(q),
        scale,
    )
    u[2:] = guard.damp(u[2:], q)
    return u, T


class TraditionalController:
    """Tracks r_d(t), the operator's commands integrated in time, with eq. 11-12."""

    name = "traditional"
    reference = "r^d(t)"  # what its own errors are measured against

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ControllerSettings,
        initial: Measurement,
        t0_s: float,
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.desired = desired_path_from(robot, settings, initial, t0_s)
        self.guard = LimitGuard(robot.q_min, robot.q_max, settings.limit_zone, settings.k_limit)
        self.scale = pinv_scale(settings.w_wheels, settings.w_joints, robot.n_joints)

    def step(self, twist: np.ndarray, meas: Measurement, dt_s: float) -> ControlOutput:
        """Eq. 11-12 against the time-based reference r_d(t), then advance r_d by dt."""
        p_d, R_d = self.desired.p, self.desired.R
        u, T = task_space_command(
            self.robot,
            self.settings,
            meas.base,
            meas.q,
            self.robot.arm(meas.q),
            p_d,
            R_d,
            twist,
            self.guard,
            self.scale,
        )
        self.desired.advance(twist, dt_s)
        return ControlOutput(u=u, p_ref=p_d, R_ref=R_d, T_world_ee=T)

    def release_before(self, k: int) -> None:
        """The caller needs no desired-path node before k; only the newest one is used here."""
        self.desired.release_before(k)
