"""The compensated controller: the perceptive frame with base compensation and catch-up (C1-C8)."""

from __future__ import annotations

import numpy as np

from coordtool.core.control.base import RELEASE_BEHIND, ControlOutput
from coordtool.core.control.compensation import (
    BasePoses,
    CatchUpSettings,
    base_transform,
    corrected_arm_pose,
    next_lead,
    pose_error,
    saturate_whole,
    twist_between,
)
from coordtool.core.control.names import COMPENSATED
from coordtool.core.control.plan import MotionPlan
from coordtool.core.control.redundancy import resolve
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.limits import LimitGuard, pinv_scale
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement

__all__ = ["PACE_MAX", "CompensatedController"]

PACE_MAX = 3.0  # the arm's progress feed-forward is at most this times the plan's (C4)


class CompensatedController:
    """Eq. 16 in the perceptive frame, the arm compensating the base, with a bounded catch-up.

    Per step (docs/theory.md C1-C8):
    - the plan is extended by the newest command and s_b projected as in eq. 15 (C1);
    - s_a is the projection of the arm's pose with the base's deviation from its plan
      removed (C3), so that compensating the base does not read as the arm's progress;
    - s* = min(s_b, s_a): a blocked subsystem stops the other (C2);
    - the reference is taken at s_r = s* + l, the lead l bounded, never beyond the
      operator, growing only as s* advances (C5);
    - the base: eq. 16 at s_r (C7); the arm: the desired end-effector pose at s_r seen
      from the measured base, its feed-forward the motion of that pose in the arm's
      frame over the last step, which holds what the base really did (C4);
    - the joint-limit damper, then one factor for the whole command (C6).
    """

    name = COMPENSATED
    reference = "r^d(s*+l)"  # what its own errors are measured against

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ControllerSettings,
        initial: Measurement,
        t0_s: float,
        catch_up: CatchUpSettings | None = None,
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.catch_up = catch_up or CatchUpSettings()
        self.plan = MotionPlan(robot, settings, initial, t0_s)
        self.desired = self.plan.desired
        self._bases = BasePoses()
        self._bases.append(self.plan.base_pose)
        self._k_b = 0
        self._k_a = 0
        self._s_star = 0.0
        self._last: Measurement | None = None
        # the arm's initial manipulability: the scale of its reach (C5)
        self._w0 = max(robot.manipulability(robot.arm(initial.q).J_a), 1e-12)
        self._s_ref = 0.0
        self._T_wa_prev: np.ndarray | None = None  # the last step's measured T_world_arm
        self._guard = LimitGuard(robot.q_min, robot.q_max, settings.limit_zone, settings.k_limit)
        scale = pinv_scale(settings.w_wheels, settings.w_joints, robot.n_joints)[2:]
        self._weighted = not np.all(scale == 1.0)
        self._scale_arm = scale
        self.limits = np.concatenate((np.full(2, robot.wheel_speed_limit), robot.qd_max))
        self.lead_m = 0.0  # the last step's lead l (for the tests and diagnostics)
        self.factor = 1.0  # the last step's saturation factor (C6)

    def step(self, twist: np.ndarray, meas: Measurement, dt_s: float) -> ControlOutput:
        """Extend the plan, locate s_b, s_a and s*, lead the reference, command, saturate."""
        plan, robot, st = self.plan, self.robot, self.settings
        grew = len(plan)
        s_operator = self.desired.s  # r^d(t): the operator's progress before this command
        plan.extend(twist, dt_s)
        grew = len(plan) > grew
        while len(self._bases) < len(plan):
            self._bases.append(plan.base_pose)
        arm = robot.arm(meas.q)
        proj_b = plan.project_base(meas, self._k_b)
        base_plan = self._bases.at(proj_b.k, proj_b.alpha)
        T_arm = corrected_arm_pose(base_plan, meas.base, robot.T_base_arm, arm.T_arm_ee)
        proj_a = plan.project_arm(T_arm, self._k_a)
        self._k_b, self._k_a = proj_b.k, proj_a.k
        s_b, s_a = proj_b.s, proj_a.s
        s_star = min(s_b, s_a)
        self._s_star = s_star
        c = self.catch_up
        reach = robot.manipulability(arm.J_a) / self._w0
        change = 0.0
        if reach < c.reach_shrink:
            change = -c.lead_rate_mps * dt_s
        elif reach >= c.reach_grow and self._moved(meas):
            change = c.lead_rate_mps * dt_s
        self._last = meas
        lead = next_lead(self.lead_m, s_operator, s_star, c.lead_max_m, change)
        self.lead_m = lead
        s_ref = s_star + lead
        ref = plan.at(s_ref)
        # the feed-forward of the segment the reference is on; at the plan's newest node
        # (s_r = s_d, the operator's own point) that of the newest command's segment, or
        # none if the operator holds (C4, C7)
        k_ff = ref.k
        if ref.k >= len(plan) - 1:
            k_ff = ref.k - 1 if grew else -1
        moving = 0.0 if k_ff < 0 else 1.0
        ff_point = ref if k_ff in (ref.k, -1) else plan.at(plan.table.base_line.s_at(k_ff))
        # the faster subsystem (ahead of s*) moves at the pace of the reference (D9)
        sigma = 0.0
        if ff_point.sdot > 0.0:
            sigma = min(1.0, max(0.0, (s_ref - self._s_ref) / (dt_s * ff_point.sdot)))
        # the arm's progress feed-forward at the pace the reference really moved, at
        # least the plan's while the arm sets s* (so it is never starved of its drive)
        pace = 0.0
        if ff_point.sdot > 0.0:
            pace = min(PACE_MAX, max(0.0, (s_ref - self._s_ref) / (dt_s * ff_point.sdot)))
        self._s_ref = s_ref
        lead_tol = st.lead_tol_m
        ff_b = moving * (sigma if s_b > s_star + lead_tol else 1.0)
        ff_a = moving * (sigma if s_a > s_star + lead_tol else 1.0)
        ff_arm = moving * (pace if s_a > s_star + lead_tol else max(1.0, pace))
        u = np.empty(robot.n_u)
        # base: eq. 16 at s_r (C7)
        e_b = ref.r_b - np.array((meas.d_b, meas.base[2]))
        u[:2] = robot.J_bu_inv @ (ff_b * ff_point.rdot_b + st.k_b * e_b)
        # arm: the desired pose at s_r seen from the measured arm base (C4)
        p_ref, R_ref = self.desired.pose_at(ref.k, ref.alpha)
        T_world_arm = base_transform(meas.base) @ robot.T_base_arm
        R_wa, p_wa = T_world_arm[:3, :3], T_world_arm[:3, 3]
        p_d, R_d = R_wa.T @ (p_ref - p_wa), R_wa.T @ R_ref
        T_a = arm.T_arm_ee
        # feed-forward: the desired path's own motion at the plan's pace (the operator's
        # twist on this segment), and the motion of the fixed desired pose in the arm's
        # frame caused by what the base really did over the last step
        seg = self._segment_twist(k_ff, dt_s) if k_ff >= 0 else np.zeros(6)
        ff = ff_arm * np.concatenate((R_wa.T @ seg[:3], R_wa.T @ seg[3:]))
        if self._T_wa_prev is not None:
            R0, p0 = self._T_wa_prev[:3, :3], self._T_wa_prev[:3, 3]
            ff += twist_between(R0.T @ (p_ref - p0), R0.T @ R_ref, p_d, R_d, dt_s)
        self._T_wa_prev = T_world_arm
        xdot = ff + st.k_a * pose_error(p_d, R_d, T_a[:3, 3], T_a[:3, :3])
        u0 = ff_a * ff_point.u_a + st.k_posture * (ref.q_a - meas.q)
        u[2:] = self._resolve_arm(arm.J_a, xdot, u0)
        u[2:] = self._guard.damp(u[2:], meas.q)
        u, self.factor = saturate_whole(u, self.limits)
        return ControlOutput(
            u=u,
            p_ref=p_ref,
            R_ref=R_ref,
            T_world_ee=T_world_arm @ T_a,
            s_star=s_star,
            s_b=s_b,
            s_a=s_a,
        )

    def _moved(self, meas: Measurement) -> bool:
        """Whether the base and the arm both moved since the last step (C5)."""
        last = self._last
        if last is None:
            return False
        still = self.catch_up.still_m
        rho = self.settings.rho_m
        base = abs(meas.d_b - last.d_b) + rho * abs(meas.base[2] - last.base[2])
        return base > still and float(np.max(np.abs(meas.q - last.q))) > still

    def _segment_twist(self, k: int, dt_s: float) -> np.ndarray:
        """(6,) the operator's twist on the desired path's segment k (zero at its end).

        Each segment is one control step of the operator's commands (a hold has none).
        """
        path = self.desired
        if k + 1 >= len(path):
            return np.zeros(6)
        p0, R0 = path.pose_at(k, 0.0)
        p1, R1 = path.pose_at(k + 1, 0.0)
        return twist_between(p0, R0, p1, R1, dt_s)

    def _resolve_arm(self, J_a: np.ndarray, xdot: np.ndarray, u0: np.ndarray) -> np.ndarray:
        """Eq. 11 on the arm, in the metric of the weighted pseudo-inverse (D12)."""
        damping = self.settings.damping
        if not self._weighted:
            return resolve(J_a, xdot, u0, damping)
        S = self._scale_arm
        return S * resolve(J_a * S, xdot, u0 / S, damping)

    def release_before(self, k: int) -> None:
        """The caller needs no desired-path node before k; nor does s* far behind its own."""
        keep = min(k, min(self._k_b, self._k_a) - RELEASE_BEHIND)
        self.plan.release_before(keep)
        self._bases.release_before(keep)
