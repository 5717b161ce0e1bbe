"""Time at the joint limits and the smallest manipulability of a run's postures."""

from __future__ import annotations

import math

import numpy as np

from coordtool.core.kinematics import MobileManipulator

__all__ = ["AT_LIMIT_FRACTION", "limit_time_s", "manipulability_min"]

AT_LIMIT_FRACTION = 0.01  # a joint this fraction of its range from a limit is at the limit


def _step_durations(t_s: np.ndarray) -> np.ndarray:
    """(N,) how long each row holds: to the next row, the last one as long as the one before."""
    if t_s.size < 2:
        return np.zeros(t_s.size)
    dt = np.diff(t_s)
    return np.append(dt, dt[-1])


def limit_time_s(robot: MobileManipulator, t_s: np.ndarray, q: np.ndarray) -> float:
    """Time [s] any joint of q (N, n) spends within AT_LIMIT_FRACTION of its range of a limit.

    Continuous joints have no limit.
    """
    bounded = np.isfinite(robot.q_max - robot.q_min)
    if not bounded.any() or not t_s.size:
        return 0.0
    lo, hi = robot.q_min[bounded], robot.q_max[bounded]
    near = AT_LIMIT_FRACTION * (hi - lo)
    qb = q[:, bounded]
    at_limit = ((qb - lo <= near) | (hi - qb <= near)).any(axis=1)
    return float(_step_durations(t_s)[at_limit].sum())


def manipulability_min(robot: MobileManipulator, q: np.ndarray) -> float:
    """The arm's smallest manipulability sqrt(det(J_a J_a^T)) over the postures q (N, n)."""
    if not q.shape[0]:
        return math.nan
    return float(robot.manipulabilities(q).min())
