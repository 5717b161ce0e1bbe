"""Motion plans indexed by s (eq. 13-14) and the perceptive references s_b, s_a, s* (eq. 15)."""

from __future__ import annotations

import numpy as np

from coordtool.core.control.polyline import Projection
from coordtool.core.control.reference import desired_path_from
from coordtool.core.control.traditional import task_space_command
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.limits import LimitGuard, pinv_scale
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement
from coordtool.kernels.plan import PlanPoint, PlanTable
from coordtool.kernels.plant import arc_step

__all__ = ["MotionPlan", "PlanPoint"]


class MotionPlan:
    """r_b^d(s), r_a^d(s) and their velocities, made as the operator's commands arrive.

    The nominal task-space controller (eq. 11-12) runs on the ideal model of the robot
    (no lag, slip or obstacles; exact integration), which has the real one's velocity
    saturation and joint limits: a plan through poses the arm cannot reach would stop
    s_a, and so s*, for good. A step is taken only when the desired
    path advances (ds > 0), so a hold has zero length in s: the hold point's outgoing
    velocity is the one with which motion resumes, and the last point is at rest.

    Per node i (PlanTable): s_i, base r_b = [d_b, theta_b] and rdot_b = J_b^u u_b, arm
    pose in the arm base frame and its twist J_a u_a, and u_a (eq. 14).
    """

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
        self._base = initial.base.astype(float).copy()
        self._d = float(initial.d_b)
        self._q = initial.q.astype(float).copy()
        self._arm = robot.arm(self._q)
        self.guard = LimitGuard(robot.q_min, robot.q_max, settings.limit_zone, settings.k_limit)
        self.scale = pinv_scale(settings.w_wheels, settings.w_joints, robot.n_joints)
        w_d, w_theta = settings.w_base
        # the node table with the polylines that s_b and s_a project on (eq. 15)
        self.table = PlanTable(
            robot.n_joints,
            w_d,
            w_theta,
            settings.w_arm_pos,
            settings.w_arm_rot,
            settings.window_back,
            settings.window_ahead,
            robot.J_bu,
            robot.wheel_speed_limit,
            robot.qd_max,
            robot.q_min,
            robot.q_max,
        )
        self._append_node()

    def _append_node(self) -> None:
        self.table.append_node(self.desired.s, self._d, self._base[2], self._arm.T_arm_ee, self._q)

    def extend(self, twist: np.ndarray, dt_s: float) -> None:
        """Take the operator's newest command (6,), held for dt_s, into the plan."""
        p_d, R_d, s_before = self.desired.p, self.desired.R, self.desired.s
        if not self.desired.advance(twist, dt_s):
            return  # a hold: no length in s, nothing to plan
        robot = self.robot
        u, _ = task_space_command(
            robot,
            self.settings,
            self._base,
            self._q,
            self._arm,
            p_d,
            R_d,
            twist,
            self.guard,
            self.scale,
        )
        sdot = (self.desired.s - s_before) / dt_s
        q = self._q.copy()  # the node's arm pose (self._arm) was computed at the old q
        v, omega = self.table.set_last_motion(u, self._arm.J_a, q, dt_s, sdot)
        arc_step(self._base, v, omega, dt_s)
        self._d += v * dt_s
        self._q = q
        self._arm = robot.arm(q)
        self._append_node()

    def __len__(self) -> int:
        return len(self.table)

    @property
    def base_pose(self) -> np.ndarray:
        """(3,) the nominal robot's base pose (x_b, y_b, theta_b) at the plan's last node."""
        return self._base.copy()

    # --- perceptive references (eq. 15) ----------------------------------------------
    def project_base(self, meas: Measurement, k_prev: int) -> Projection:
        """s_b = argmin_s (r_b^d(s) - r_b)^T W_b (r_b^d(s) - r_b), windowed."""
        return self.table.project_base(meas.d_b, meas.base[2], k_prev)

    def project_arm(self, T_arm_ee: np.ndarray, k_prev: int) -> Projection:
        """s_a = argmin_s (r_a^d(s) - r_a)^T W_a (r_a^d(s) - r_a), windowed."""
        return self.table.project_arm(T_arm_ee, k_prev)

    def at(self, s: float) -> PlanPoint:
        """The plan at progress s: interpolated references, the segment's feed-forward."""
        return self.table.at(s)

    def release_before(self, k: int) -> None:
        """Nodes before k will not be asked for again (their memory may be reused)."""
        self.table.release_before(k)
        self.desired.release_before(k)
