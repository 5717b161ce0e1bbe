"""Planar base pose integrated from wheel angles: differential drive or skid-steer."""

from __future__ import annotations

import numpy as np

__all__ = ["integrate_wheels"]


def integrate_wheels(
    wheel_rad: np.ndarray,
    wheel_radius_m: float,
    track_width_m: float,
    turning_efficiency: float = 1.0,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """(N, 3) base pose x [m], y [m], theta [rad] from left and right wheel angles (N, 2).

    Each interval moves d = r (dphi_l + dphi_r) / 2 along the heading at its middle and
    turns dtheta = eta r (dphi_r - dphi_l) / W (eta = 1 for a differential drive; a
    skid-steer base turns less than its wheels say), exact for a constant-curvature arc
    up to O(dtheta^3).

    Args:
        wheel_rad: (N, 2) wheel angles [rad], left then right.
        wheel_radius_m, track_width_m: the base geometry.
        turning_efficiency: eta in (0, 1].
        start: (3,) pose at the first sample; the origin when None.
    """
    phi = np.asarray(wheel_rad, float)
    d_phi = np.diff(phi, axis=0)
    dd = wheel_radius_m * (d_phi[:, 0] + d_phi[:, 1]) / 2
    dth = turning_efficiency * wheel_radius_m * (d_phi[:, 1] - d_phi[:, 0]) / track_width_m
    x0, y0, th0 = (0.0, 0.0, 0.0) if start is None else (float(v) for v in start)
    th = th0 + np.concatenate([[0.0], np.cumsum(dth)])
    mid = (th[1:] + th[:-1]) / 2
    x = x0 + np.concatenate([[0.0], np.cumsum(dd * np.cos(mid))])
    y = y0 + np.concatenate([[0.0], np.cumsum(dd * np.sin(mid))])
    return np.column_stack([x, y, th])
