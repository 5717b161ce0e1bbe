"""Redundancy resolution (eq. 11): damped pseudo-inverse and null-space motion."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.control import resolve_task
from coordtool.linalg import spd_solve

__all__ = ["damped_pinv", "resolve"]


def damped_pinv(J: np.ndarray, damping: float) -> np.ndarray:
    """J^+ = J^T (J J^T + damping^2 I)^-1, (n, m) for an (m, n) J with m <= n.

    With damping = 0 this is the Moore-Penrose pseudo-inverse of a full-row-rank J.
    """
    A = J @ J.T
    A.flat[:: A.shape[0] + 1] += damping * damping
    return spd_solve(A, J).T


def resolve(J: np.ndarray, xdot: np.ndarray, u0: np.ndarray, damping: float) -> np.ndarray:
    """u = J^+ xdot + (I - J^+ J) u0 of eq. 11, as u0 + J^+ (xdot - J u0): one m x m solve.

    The compiled solve the controllers use: Cholesky, or the pseudo-inverse when
    J J^T + damping^2 I is singular (an undamped J at a singularity).

    Args:
        J: (6, n) task Jacobian.
        xdot: (6,) desired task velocity.
        u0: (n,) secondary-task velocity, projected into the null space of J.
        damping: damping of the pseudo-inverse (0 for Moore-Penrose).
    """
    u = np.empty(J.shape[1])
    resolve_task(u, J, np.ascontiguousarray(xdot, float), np.ascontiguousarray(u0, float), damping)
    return u
