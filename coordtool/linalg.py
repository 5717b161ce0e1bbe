"""Small dense linear algebra for the control loop (6x6 systems, many times a second)."""

from __future__ import annotations

import numpy as np
from eigenpy import LLT, ComputationInfo

__all__ = ["spd_solve"]


def spd_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A^-1 B for a symmetric positive-definite A, by Cholesky (Eigen's LLT via eigenpy).

    Falls back to least squares when A is singular (e.g. an undamped singular Jacobian).
    Eigen's LLT has a fraction of numpy.linalg.solve's per-call cost on 6x6 systems.
    """
    llt = LLT(A)
    if llt.info() == ComputationInfo.Success:
        return llt.solve(B)
    return np.linalg.lstsq(A, B, rcond=None)[0]
