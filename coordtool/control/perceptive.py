"""Planning and control in the perceptive reference frame (eq. 15-16)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.config import ControllerSettings
from coordtool.control.base import ControlOutput, Measurement
from coordtool.control.plan import MotionPlan, PlanPoint
from coordtool.control.redundancy import resolve
from coordtool.kernels.control import arm_command, world_ee
from coordtool.kinematics import ArmKinematics, MobileManipulator

__all__ = ["PerceptiveController"]


class PerceptiveController:
    """Eq. 16 at s* = min(s_b, s_a), with the plan extended online from the commands.

    u_b = (J_b^u)^-1 (rdot_b^d(s*) + k_b (r_b^d(s*) - r_b))
    u_a = J_a^+ (rdot_a^d(s*) + k_a (r_a^d(s*) - r_a)) + (I - J_a^+ J_a) u_a^d(s*)

    The null-space term (not in the paper) keeps the arm on the plan's posture, so on an
    ideal robot the arm follows the plan exactly instead of only its end-effector.

    The subsystem that is ahead (its own s above s*) has its feed-forward scaled by
    sigma = (ds*/dt) / (ds/dt of the plan) in [0, 1]: it moves at the pace at which s*
    actually advances, so it waits for the slower one instead of running ahead of a
    frozen reference by rdot / k (the paper: "slow down the motion of the faster one
    until the slower one catches up"). The subsystem that sets s* keeps the full plan
    feed-forward, so it is never starved of its own drive.
    """

    name = "perceptive"

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ControllerSettings,
        initial: Measurement,
        t0_s: float,
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.plan = MotionPlan(robot, settings, initial, t0_s)
        self.desired = self.plan.desired
        self._k_b = 0
        self._k_a = 0
        self._s_star = 0.0

    def step(self, twist: np.ndarray, meas: Measurement, dt_s: float) -> ControlOutput:
        """Extend the plan by the new command, locate s* from the measurement, apply eq. 16."""
        plan, robot, settings = self.plan, self.robot, self.settings
        # s* for this instant uses the plan up to the newest command, never beyond it.
        plan.extend(twist, dt_s)
        arm = robot.arm(meas.q)
        proj_b = plan.project_base(meas, self._k_b)
        proj_a = plan.project_arm(arm.T_arm_ee, self._k_a)
        self._k_b, self._k_a = proj_b.k, proj_a.k
        s_star = min(proj_b.s, proj_a.s)
        ref = plan.at(s_star)
        sigma = 0.0
        if ref.sdot > 0.0:
            sigma = min(1.0, max(0.0, (s_star - self._s_star) / (dt_s * ref.sdot)))
        self._s_star = s_star
        lead = s_star + settings.lead_tol_m
        ff_base = sigma if proj_b.s > lead else 1.0
        ff_arm = sigma if proj_a.s > lead else 1.0

        p_ref, R_ref = plan.desired.pose_at(ref.k, ref.alpha)
        if settings.arm_reference == "world":
            T_world_arm = robot.world_arm(meas.base)
            R_arm_world = T_world_arm[:3, :3].T
            p_a = R_arm_world @ (p_ref - T_world_arm[:3, 3])
            R_a = R_arm_world @ R_ref
        else:
            p_a, R_a = ref.p_a, ref.R_a

        u = np.empty(robot.n_u)
        # base: u_b = (J_b^u)^-1 (rdot_b^d + k_b e_b), the 2x2 map in plain floats
        (a, b), (c, d) = robot.J_bu_inv.tolist()
        d_ref, th_ref = ref.r_b.tolist()
        v_ref, w_ref = ref.rdot_b.tolist()
        v = ff_base * v_ref + settings.k_b * (d_ref - meas.d_b)
        w = ff_base * w_ref + settings.k_b * (th_ref - float(meas.base[2]))
        u[0], u[1] = a * v + b * w, c * v + d * w
        u_a = u[2:]
        T_a = arm.T_arm_ee
        if not arm_command(
            u_a,
            arm.J_a,
            T_a,
            p_a,
            R_a,
            ref.twist_a,
            ref.u_a,
            ff_arm,
            settings.k_a,
            settings.damping,
        ):
            u_a[:] = _singular_arm_command(arm, p_a, R_a, ref, ff_arm, settings)
        T_world_ee = np.empty((4, 4))
        world_ee(T_world_ee, meas.base, robot.T_base_arm, T_a)

        return ControlOutput(
            u=u,
            p_ref=p_ref,
            R_ref=R_ref,
            T_world_ee=T_world_ee,
            s_star=s_star,
            s_b=proj_b.s,
            s_a=proj_a.s,
        )

    def release_before(self, k: int) -> None:
        """The caller needs no desired-path node before k; nor does the next step's s*.

        The next projections start window_back segments behind this step's, and s* and
        the plan point lie at or after the earlier of the two.
        """
        own = min(self._k_b, self._k_a) - self.settings.window_back - 1
        self.plan.release_before(min(k, own))


def _singular_arm_command(
    arm: ArmKinematics,
    p_a: np.ndarray,
    R_a: np.ndarray,
    ref: PlanPoint,
    ff_arm: float,
    settings: ControllerSettings,
) -> np.ndarray:
    """The arm's command in numpy, with a least-squares solve for a singular J_a J_a^T."""
    T_a = arm.T_arm_ee
    xdot = np.empty(6)
    xdot[:3] = ff_arm * ref.twist_a[:3] + settings.k_a * (p_a - T_a[:3, 3])
    xdot[3:] = ff_arm * ref.twist_a[3:] + settings.k_a * pin.log3(R_a @ T_a[:3, :3].T)
    return resolve(arm.J_a, xdot, ff_arm * ref.u_a, settings.damping)
