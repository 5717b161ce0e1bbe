"""What every controller takes and returns: measurements in, motor velocities out."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from coordtool.core.control.reference import DesiredPath
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement

__all__ = ["RELEASE_BEHIND", "ControlOutput", "Controller"]


# Path nodes kept behind the earliest projection when the rest are released: projections
# may walk back along the path a few segments per step, and never search released nodes.
RELEASE_BEHIND = 1024


class ControlOutput(NamedTuple):
    """One control step.

    Immutable; a NamedTuple for its per-step cost, as Measurement.

    Attributes:
        u: (2+n,) commanded motor velocities [u_l, u_r, u_1..u_n] (rad/s), pre-saturation.
        p_ref: (3,) the controller's own end-effector reference position (world) [m].
        R_ref: (3, 3) its reference orientation (world).
        T_world_ee: (4, 4) end-effector pose computed from the measurement (world).
        s_star, s_b, s_a: perceptive references [m] (NaN for a time-based controller).
    """

    u: np.ndarray
    p_ref: np.ndarray
    R_ref: np.ndarray
    T_world_ee: np.ndarray
    s_star: float = float("nan")
    s_b: float = float("nan")
    s_a: float = float("nan")


class Controller(Protocol):
    """A controller of the mobile manipulator, stepped at the control rate.

    Attributes:
        desired: the operator's desired path r_d, integrated by the controller from the
            commands it has been given (the loop measures progress and contour on it; its
            polyline is the loop's tracker's, released behind it by the loop).
        reference: what its own errors (e_pos, e_yaw, e_rot) are measured against, e.g.
            "r^d(t)" or "r^d(s*)", as metrics.json names it.
    """

    desired: DesiredPath
    reference: str

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ControllerSettings,
        initial: Measurement,
        t0_s: float,
    ) -> None: ...

    def step(self, twist: np.ndarray, meas: Measurement, dt_s: float) -> ControlOutput:
        """Motor velocities for the coming step.

        Args:
            twist: (6,) operator command [v; omega] (world-aligned at the end-effector),
                held over the coming dt_s.
            meas: what the robot measured now.
            dt_s: control period [s].
        """
        ...

    def release_before(self, k: int) -> None:
        """The caller will not ask for desired-path nodes before k (memory may be reused)."""
        ...
