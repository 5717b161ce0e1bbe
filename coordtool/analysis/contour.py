"""Contour error, lag and progress of an end-effector against the desired path."""

from __future__ import annotations

import numpy as np

from coordtool.control.reference import DesiredPath, pose_embedding

__all__ = ["PathTracker"]


class PathTracker:
    """Follows an end-effector along a desired path by windowed projection.

    The projection uses the same pose metric as the plan (position plus rho-weighted
    rotation), so pure rotations of the path are told apart; the contour error is the
    position distance to the projected point; the lag is how long ago the operator's
    desired pose left that point (zero when the end-effector is ahead or on time).
    """

    def __init__(self, path: DesiredPath) -> None:
        self.path = path
        self._k = 0
        self._w_rot = path.rho_m**2

    def update(self, p: np.ndarray, R: np.ndarray, t_s: float) -> tuple[float, float, float]:
        """Contour error [m], progress s [m] and lag [s] of the pose (p, R) at time t_s."""
        proj = self.path.polyline.project(pose_embedding(p, R, 1.0, self._w_rot), self._k)
        self._k = k = proj.k
        alpha = proj.alpha
        if alpha >= 1.0:  # the end of segment k is node k + 1, which may be a hold
            k, alpha = k + 1, 0.0
        p_c, _ = self.path.pose_at(k, alpha)
        lag = max(0.0, t_s - self.path.depart_time(k, alpha))
        return float(np.linalg.norm(p_c - p)), proj.s, lag
