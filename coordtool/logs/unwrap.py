"""np.unwrap of an angle series given window by window: the numbers of unwrapping it whole."""

from __future__ import annotations

import numpy as np

__all__ = ["unwrap_continued"]


def unwrap_continued(theta: np.ndarray, correction: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(K,) theta unwrapped from a running correction, and (K,) the correction at each sample.

    np.unwrap's phase corrections (period 2 pi, computed as it computes them) summed in
    order from ``correction``, the running sum at theta[0]: the sample before a window's
    first (the last of the window before, corrected by it) or the series' first (0).
    Window after window, the samples after theta[0] get np.unwrap's numbers of the whole
    series; theta[0] + 0.0 is theta[0] except for -0.0, which np.unwrap leaves as it is.

    Args:
        theta: (K,) angles [rad], K >= 1.
        correction: the running correction at theta[0] [rad].
    """
    dd = np.diff(theta)
    ddmod = np.mod(dd + np.pi, 2 * np.pi) - np.pi
    ddmod = np.where((ddmod == -np.pi) & (dd > 0), np.pi, ddmod)
    fix = np.where(np.abs(dd) < np.pi, 0.0, ddmod - dd)
    total = np.cumsum(np.concatenate([[correction], fix]))
    return theta + total, total
