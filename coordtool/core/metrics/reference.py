"""r^d(t), the time-based desired pose, and the errors of a trace against it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from coordtool.core.control.reference import desired_path_from
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement
from coordtool.core.trace import ControllerTrace

__all__ = [
    "RELEASE_EVERY",
    "RELEASE_KEEP",
    "ReferenceRows",
    "TimeReference",
    "TimeReferenceStream",
    "pose_errors",
    "rotations_from_rpy",
    "time_errors",
    "time_reference",
]

RELEASE_EVERY = 4096  # steps of r^d(t) between releases of the path's nodes behind it
RELEASE_KEEP = 2  # nodes kept at a release: the newest pose's (never looked behind)


@dataclass(frozen=True, slots=True)
class TimeReference:
    """The time-based desired pose r^d(t) on a control grid (N steps).

    Attributes:
        t_s: (N,) control instants [s].
        p: (N, 3) desired end-effector position [m], world.
        R: (N, 3, 3) desired end-effector orientation, world.
    """

    t_s: np.ndarray
    p: np.ndarray
    R: np.ndarray

    def rows(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """(K, 3) p and (K, 3, 3) R of steps a..b (fewer where the reference ends)."""
        return self.p[a:b], self.R[a:b]


class ReferenceRows(Protocol):
    """r^d(t) by step index: a TimeReference, or a TimeReferenceStream read in order."""

    def rows(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]: ...


class TimeReferenceStream:
    """r^d(t) computed block by block, as time_reference computes it whole.

    rows(a, b) must be asked for in order (a the previous b); nothing per step of the
    whole run is kept.
    """

    def __init__(
        self, robot: MobileManipulator, control: ControllerSettings, inputs: SimInputs
    ) -> None:
        self.t0_s, self.dt_s = inputs.window_s[0], inputs.dt_s
        base, q = np.asarray(inputs.initial.base, float), np.asarray(inputs.initial.q, float)
        initial = Measurement(base, 0.0, q)
        self.path = desired_path_from(robot, control, initial, self.t0_s)
        self.commands = inputs.commands
        self.k = 0

    def rows(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """(b - a, 3) p and (b - a, 3, 3) R of steps a..b; a must be the previous call's b."""
        if a != self.k or b < a:
            raise ValueError(f"TimeReferenceStream: steps {a}..{b} asked for after {self.k}")
        dt = self.dt_s
        twists = self.commands.sample(self.t0_s + np.arange(a, b) * dt)
        p, R = np.empty((b - a, 3)), np.empty((b - a, 3, 3))
        # compiled: per step the newest pose, then advance; the nodes behind are released
        self.path.advance_rows(twists, dt, p, R, a, RELEASE_EVERY, RELEASE_KEEP)
        self.k = b
        return p, R


def time_reference(
    robot: MobileManipulator, control: ControllerSettings, inputs: SimInputs, steps: int
) -> TimeReference:
    """r^d(t): the commands integrated from the initial pose, as the traditional controller's.

    Args:
        robot: the robot (FK of the initial state).
        control: rho_m and the windows of the desired path.
        inputs: the commands, initial state and rate.
        steps: control steps to cover (the longest trace's).
    """
    t = inputs.window_s[0] + np.arange(steps) * inputs.dt_s
    p, R = TimeReferenceStream(robot, control, inputs).rows(0, steps)
    return TimeReference(t, p, R)


def rotations_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(N, 3, 3) R = Rz(yaw) Ry(pitch) Rx(roll) of (N, 3) roll, pitch, yaw (Pinocchio's rpy)."""
    cr, sr = np.cos(rpy[:, 0]), np.sin(rpy[:, 0])
    cp, sp = np.cos(rpy[:, 1]), np.sin(rpy[:, 1])
    cy, sy = np.cos(rpy[:, 2]), np.sin(rpy[:, 2])
    R = np.empty((rpy.shape[0], 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = -sp, cp * sr, cp * cr
    return R


def time_errors(
    trace: ControllerTrace, ref: TimeReference
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K,) position [m], yaw (wrapped) [rad] and rotation [rad] errors against r^d(t).

    The trace's steps are the reference's first K = min(steps) instants; the errors are
    |p_d - p|, yaw_d - yaw wrapped to [-pi, pi) and |log(R_d R^T)|, as a controller's own.
    """
    n = min(trace.steps, ref.t_s.size)
    return pose_errors(trace.pose[:n], ref.p[:n], ref.R[:n])


def pose_errors(
    pose: np.ndarray, p_d: np.ndarray, R_d: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """time_errors of the poses (K, 6) against p_d (K, 3), R_d (K, 3, 3), row by row."""
    p, R = pose[:, :3], rotations_from_rpy(pose[:, 3:])
    e_pos = np.linalg.norm(p_d - p, axis=1)
    yaw_d = np.arctan2(R_d[:, 1, 0], R_d[:, 0, 0])
    e_yaw = (yaw_d - pose[:, 5] + np.pi) % (2 * np.pi) - np.pi
    cos = (np.einsum("nij,nij->n", R_d, R) - 1.0) / 2.0  # trace(R_d R^T) = sum R_d * R
    e_rot = np.arccos(np.clip(cos, -1.0, 1.0))
    return e_pos, e_yaw, e_rot
