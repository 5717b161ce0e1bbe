"""The operator's desired end-effector path: twists integrated in time, indexed by progress s."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from coordtool.kernels.path import DesiredPath

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator
    from coordtool.core.settings import ControllerSettings
    from coordtool.core.state import Measurement

__all__ = ["DesiredPath", "arc_length_rate", "desired_path_from", "pose_embedding"]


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


def arc_length_rate(twist: np.ndarray, rho_m: float) -> float:
    """Generalised arc-length rate ds/dt = sqrt(|v|^2 + (rho |omega|)^2) [m/s].

    rho = 0 is the paper's exact definition (distance travelled by the end-effector).
    DesiredPath (compiled) advances s by this rate.
    """
    vx, vy, vz, wx, wy, wz = twist.tolist()
    return math.sqrt(vx * vx + vy * vy + vz * vz + rho_m * rho_m * (wx * wx + wy * wy + wz * wz))


def pose_embedding(p: np.ndarray, R: np.ndarray, w_pos: float, w_rot: float) -> np.ndarray:
    """A pose as a Euclidean vector: squared distances are w_pos |dp|^2 + w_rot theta^2.

    The rotation enters through its matrix: |R1 - R2|_F^2 = 4 (1 - cos theta) ~ 2 theta^2,
    so sqrt(w_rot / 2) vec(R) weighs a small rotation theta by w_rot theta^2. The
    compiled projections (Polyline.project_pose) embed poses the same way.
    """
    out = np.empty(12)
    out[:3] = np.sqrt(w_pos) * p
    out[3:] = np.sqrt(0.5 * w_rot) * R.reshape(9)
    return out
