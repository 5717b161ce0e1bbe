"""Contour error, lag and progress of an end-effector against the desired path."""

from __future__ import annotations

from coordtool.core.control.reference import DesiredPath
from coordtool.kernels.tracking import Tracker

__all__ = ["PathTracker"]


class PathTracker(Tracker):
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

    The arithmetic is the kernel's (kernels/tracking.pyx `Tracker`): `update(p (3,),
    R (3, 3), t_s)` gives the contour error [m], progress s [m] and lag [s], `k` is the
    segment of the last projection (global index), `w_rot` the rotation's weight (rho_m^2),
    and the compiled loop steps this same object.
    """

    __slots__ = ()

    def __init__(self, path: DesiredPath, lag_tol_m: float = 1e-3) -> None:
        super().__init__(path, path.rho_m**2, lag_tol_m)
