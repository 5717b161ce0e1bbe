"""Redundancy resolution (eq. 11): the compiled damped solve, shapes checked."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.control import resolve_task

__all__ = ["resolve"]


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
    J = np.ascontiguousarray(J, float)
    if J.ndim != 2 or J.shape[0] != 6 or np.shape(xdot) != (6,) or np.shape(u0) != (J.shape[1],):
        raise ValueError(
            f"resolve: expected J (6, n), xdot (6,), u0 (n,); got {J.shape}, "
            f"{np.shape(xdot)}, {np.shape(u0)}"
        )
    u = np.empty(J.shape[1])
    resolve_task(u, J, np.ascontiguousarray(xdot, float), np.ascontiguousarray(u0, float), damping)
    return u
