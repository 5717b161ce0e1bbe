"""Planning and control in the perceptive reference frame (eq. 15-16)."""

from __future__ import annotations

import numpy as np

from coordtool.core.control.base import RELEASE_BEHIND, ControlOutput
from coordtool.core.control.plan import MotionPlan
from coordtool.core.kinematics import ArmKinematics, MobileManipulator
from coordtool.core.limits import LimitGuard, pinv_scale
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement
from coordtool.kernels.control import perceptive_command

__all__ = ["PerceptiveController"]


class PerceptiveController:
    """Eq. 16 at s* = min(s_b, s_a), with the plan extended online from the commands.

    u_b = (J_b^u)^-1 (rdot_b^d(s*) + k_b (r_b^d(s*) - r_b))
    u_a = J_a^+ (rdot_a^d(s*) + k_a (r_a^d(s*) - r_a))
          + (I - J_a^+ J_a) (u_a^d(s*) + k_posture (q^d(s*) - q))

    The null-space term (not in the paper) keeps the arm on the plan's posture: the
    plan's joint velocities, so that on an ideal robot the arm follows the plan exactly
    instead of only its end-effector, and a pull towards the plan's joints, so that the
    redundancy cannot drift until a joint stops at a limit the plan avoids (which stops
    s_a, and so s*, for good).

    The subsystem that is ahead (its own s above s*) has its feed-forward scaled by
    sigma = (ds*/dt) / (ds/dt of the plan) in [0, 1]: it moves at the pace at which s*
    actually advances, so it waits for the slower one instead of running ahead of a
    frozen reference by rdot / k (the paper: "slow down the motion of the faster one
    until the slower one catches up"). The subsystem that sets s* keeps the full plan
    feed-forward, so it is never starved of its own drive.
    """

    name = "perceptive"
    reference = "r^d(s*)"  # what its own errors are measured against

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
        self.world_reference = settings.arm_reference == "world"
        self._guard = LimitGuard(robot.q_min, robot.q_max, settings.limit_zone, settings.k_limit)
        self._scale_arm = pinv_scale(settings.w_wheels, settings.w_joints, robot.n_joints)[2:]
        # the arm follows the plan's posture (k_posture), whose nominal robot already
        # avoids the limits: a second push would make it differ from the plan on an ideal
        # robot (claim 1); the damper below still keeps the measured joints off the limits
        self._no_push = np.zeros(robot.n_joints)

    def step(self, twist: np.ndarray, meas: Measurement, dt_s: float) -> ControlOutput:
        """Extend the plan by the new command, locate s* from the measurement, apply eq. 16."""
        plan = self.plan
        # s* for this instant uses the plan up to the newest command, never beyond it.
        plan.extend(twist, dt_s)
        arm = self.robot.arm(meas.q)
        proj_b = plan.project_base(meas, self._k_b)
        proj_a = plan.project_arm(arm.T_arm_ee, self._k_a)
        self._k_b, self._k_a = proj_b.k, proj_a.k
        return self.command(meas, arm, proj_b.s, proj_a.s, dt_s)

    def command(
        self, meas: Measurement, arm: ArmKinematics, s_b: float, s_a: float, dt_s: float
    ) -> ControlOutput:
        """Eq. 16 at s* = min(s_b, s_a) for the measurement and its arm kinematics.

        Args:
            meas: the measurement; arm: robot.arm(meas.q).
            s_b, s_a: the projections of the measured base and arm on the plan (eq. 15).
            dt_s: control period [s] (sigma is the pace of s* over it).
        """
        plan, robot, settings = self.plan, self.robot, self.settings
        u = np.empty(robot.n_u)
        T_world_ee = np.empty((4, 4))
        p_ref = np.empty(3)
        R_ref = np.empty((3, 3))
        self._s_star = perceptive_command(
            u,
            T_world_ee,
            p_ref,
            R_ref,
            plan.table,
            plan.desired,
            s_b,
            s_a,
            self._s_star,
            dt_s,
            arm.J_a,
            arm.T_arm_ee,
            meas.q,
            meas.base,
            meas.d_b,
            robot.T_base_arm,
            robot.J_bu_inv,
            settings.k_b,
            settings.k_a,
            settings.k_posture,
            settings.damping,
            settings.lead_tol_m,
            self.world_reference,
            self._no_push,
            self._scale_arm,
        )
        u[2:] = self._guard.damp(u[2:], meas.q)
        return ControlOutput(
            u=u,
            p_ref=p_ref,
            R_ref=R_ref,
            T_world_ee=T_world_ee,
            s_star=self._s_star,
            s_b=s_b,
            s_a=s_a,
        )

    def release_before(self, k: int) -> None:
        """The caller needs no desired-path node before k; nor does s* far behind its own.

        The plan and the path's poses stay from s* on, which may be behind k (the loop
        releases the path's polyline behind its tracker itself).
        """
        own = min(self._k_b, self._k_a) - RELEASE_BEHIND
        self.plan.release_before(min(k, own))
