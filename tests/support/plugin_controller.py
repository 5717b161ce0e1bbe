"""A controller written outside the package (docs/controllers.md's worked example)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from coordtool.core.control import ControlOutput, task_space_command
from coordtool.core.control.reference import desired_path_from
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.limits import LimitGuard, pinv_scale
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement


class StiffTracker:
    """Tracks r^d(t) as the traditional controller does (eq. 11-12), with GAIN x its k_r."""

    GAIN = 3.0
    reference = "r^d(t)"  # what its own errors (e_pos, e_yaw, e_rot) are measured against

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ControllerSettings,
        initial: Measurement,
        t0_s: float,
    ) -> None:
        self.robot = robot
        self.settings = replace(settings, k_r=self.GAIN * settings.k_r)
        # the operator's path, integrated from the commands: the loop measures on it
        self.desired = desired_path_from(robot, settings, initial, t0_s)
        self.guard = LimitGuard(robot.q_min, robot.q_max, settings.limit_zone, settings.k_limit)
        self.scale = pinv_scale(settings.w_wheels, settings.w_joints, robot.n_joints)

    def step(self, twist: np.ndarray, meas: Measurement, dt_s: float) -> ControlOutput:
        """The motor velocities toward r^d(t) now; then r^d advances under the twist."""
        p_d, R_d = self.desired.p, self.desired.R
        arm = self.robot.arm(meas.q)
        u, T = task_space_command(
            self.robot, self.settings, meas.base, meas.q, arm, p_d, R_d, twist,
            self.guard, self.scale,
        )  # fmt: skip
        self.desired.advance(twist, dt_s)
        return ControlOutput(u=u, p_ref=p_d, R_ref=R_d, T_world_ee=T)

    def release_before(self, k: int) -> None:
        """Nodes of the desired path before k will not be asked for again."""
        self.desired.release_before(k)


class NoStep:
    """Not a controller: it has no step."""

    reference = "r^d(t)"

    def __init__(self, robot: object, settings: object, initial: object, t0_s: float) -> None:
        del robot, settings, initial, t0_s

    def release_before(self, k: int) -> None:
        del k


class NoPath(NoStep):
    """Not a controller: it has a step but no desired path for the loop to measure on."""

    desired = None

    def step(self, twist: object, meas: object, dt_s: float) -> None:
        del twist, meas, dt_s
