"""The operator's desired end-effector path: twists integrated in time, indexed by progress s."""

from __future__ import annotations

from typing import TYPE_CHECKING

from coordtool.kernels.path import DesiredPath

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator
    from coordtool.core.settings import ControllerSettings
    from coordtool.core.state import Measurement

__all__ = ["DesiredPath", "desired_path_from"]


def desired_path_from(
    robot: MobileManipulator, settings: ControllerSettings, initial: Measurement, t0_s: float
) -> DesiredPath:
    """The operator's desired path, starting at the end-effector pose of `initial` at t0_s."""
    return DesiredPath(
        robot.fk(initial.base, initial.q),
        t0_s,
        settings.rho_m,
        settings.window_back,
        settings.window_ahead,
    )
