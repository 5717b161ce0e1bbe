"""Redundancy resolution (eq. 11): the compiled damped solve the controllers run."""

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

    Raises:
        ValueError: the shapes do not fit (checked by the kernel).
    """
    J = np.ascontiguousarray(J, float)
    u = np.empty(np.shape(J)[-1])
    resolve_task(u, J, np.ascontiguousarray(xdot, float), np.ascontiguousarray(u0, float), damping)
    return u
