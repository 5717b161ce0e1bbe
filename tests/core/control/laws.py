"""Independent numpy forms of the control laws, for the tests that check the kernels."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def rotation(rng: np.random.Generator, angle: float | None = None) -> np.ndarray:
    """A random rotation (of the given angle)."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return pin.exp3(axis * (rng.uniform(0, np.pi) if angle is None else angle))


def eq_11(J: np.ndarray, xdot: np.ndarray, u0: np.ndarray, damping: float) -> np.ndarray:
    """u = J^+ xdot + (I - J^+ J) u0 with numpy's SVD pseudo-inverse (damped: closed form)."""
    if damping == 0.0:
        P = np.linalg.pinv(J)
    else:
        P = J.T @ np.linalg.inv(J @ J.T + damping**2 * np.eye(6))
    return P @ xdot + (np.eye(J.shape[1]) - P @ J) @ u0
