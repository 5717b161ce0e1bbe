"""Contour error, lag and progress of an end-effector against the desired path."""

from __future__ import annotations

import numpy as np

from coordtool.core.control.reference import DesiredPath

__all__ = ["PathTracker"]


class PathTracker:
    """Follows an end-effector along a desired path by windowed projection.

    The projection uses the same pose metric as the plan (position plus rho-weighted
    rotation), so pure rotations of the path are told apart; the contour error is the
    position distance to the projected point; the lag is how long ago the operator's
    desired pose left the point lag_tol_m further along the path (zero when the
    end-effector is ahead or on time, or within lag_tol_m of a hold).

    The window follows the previous projection, which can lose the end-effector where the
    path passes near an older part of itself: over an hour of spaceball commands it crept
    back 700 segments, and elsewhere stayed on a fold while the end-effector went on,
    1.4 m away. So two more windows are searched, around the furthest segment reached and
    at the path's end, when the followed one does not cover them and the end-effector is
    nearer to their node (that segment, the last node) than to the followed result; the
    closest point wins (the followed one on a tie).
    """

    def __init__(self, path: DesiredPath, lag_tol_m: float = 1e-3) -> None:
        self.path = path
        self._k = 0
        self._k_front = 0  # the furthest segment reached
        self._w_rot = path.rho_m**2
        self.lag_tol_m = lag_tol_m

    def update(self, p: np.ndarray, R: np.ndarray, t_s: float) -> tuple[float, float, float]:
        """Contour error [m], progress s [m] and lag [s] of the pose (p, R) at time t_s."""
        path = self.path
        line = path.polyline
        proj = line.project_pose(p, R, 1.0, self._w_rot, self._k)
        back, ahead = line.window_back, line.window_ahead
        w_rot = self._w_rot
        # the windows at the furthest segment reached and at the path's end, where the
        # followed one does not cover them and their own node is nearer than its result
        last = len(line) - 1
        for k, node in ((self._k_front, self._k_front), (max(0, last - 1 - ahead), last)):
            outside = k - back > self._k + ahead or k + ahead < self._k - back
            if outside and line.node_dist2(p, R, 1.0, w_rot, node) < proj.dist2:
                other = line.project_pose(p, R, 1.0, w_rot, k)
                if other.dist2 < proj.dist2:
                    proj = other
        self._k = proj.k
        self._k_front = max(self._k_front, proj.k)
        # the lag is read lag_tol_m further along the path: an end-effector a few microns
        # short of a hold point is at the hold, not one whole hold behind the operator
        k, alpha = line.locate(min(proj.s + self.lag_tol_m, path.length))
        if alpha >= 1.0:  # the end of segment k is node k + 1, which may be a hold
            k, alpha = k + 1, 0.0
        lag = max(0.0, t_s - path.depart_time(k, alpha))
        return path.distance_to(proj.k, proj.alpha, p), proj.s, lag

    @property
    def w_rot(self) -> float:
        """The rotation's weight in the pose metric (rho_m^2)."""
        return self._w_rot

    @property
    def k(self) -> int:
        """Segment of the last projection (global index)."""
        return self._k
