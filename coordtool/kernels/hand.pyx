# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""An operator's hand on a spaceball: the twist follows each segment's target with a lag."""

import numpy as np

from libc.math cimport fabs, sqrt

from coordtool.kernels.checks cimport need_shape, need_size

cdef double _NEAR = 1e-12  # |norm - deadband| / deadband within which numpy's norm decides


cdef inline int _sign(double x) noexcept:
    return (x > 0.0) - (x < 0.0)


cdef bint _below(double* tw, double deadband) except -1:
    """|tw| < deadband, as np.linalg.norm gives |tw| (numpy's own norm when it is close)."""
    cdef double sq = 0.0, norm
    cdef int k
    for k in range(6):
        sq += tw[k] * tw[k]
    norm = sqrt(sq)
    if fabs(norm - deadband) > _NEAR * deadband:
        return norm < deadband
    # the last bits of a BLAS dot may differ from this sum: numpy decides, as it did
    return float(np.linalg.norm(np.array([tw[0], tw[1], tw[2], tw[3], tw[4], tw[5]]))) < deadband


def hand_twists(const long long[::1] starts, const double[:, ::1] targets, double[:, ::1] out,
                double smooth, double dt, const double[::1] bands, double deadband):
    """out[i] (6,): the hand's twist at sample i, segment m over samples starts[m]..

    Per sample, the segment's target (a copy, changed in place) turns back where the
    integrated height or tilt (twist[2], [3], [4] times dt, summed) is beyond its band
    (bands[0], [1], [2]) and the target pushes further; twist += (target - twist) *
    smooth; a zero target and |twist| < deadband make the twist zero.
    """
    cdef Py_ssize_t n = out.shape[0], m_count = starts.shape[0], m, i, end
    cdef double g[6]
    cdef double tw[6]
    cdef double acc[3]
    cdef int k
    cdef bint moving
    need_shape(targets.shape[0], targets.shape[1], m_count, 6, "hand_twists", "targets")
    need_shape(out.shape[0], out.shape[1], n, 6, "hand_twists", "out")
    need_size(bands.shape[0], 3, "hand_twists", "bands")
    if m_count == 0 and n:
        raise ValueError(f"hand_twists: no segment for {n} samples")
    for m in range(m_count):
        if starts[m] < (starts[m - 1] if m else 0) or starts[m] > n or (m == 0 and starts[0]):
            raise ValueError(
                f"hand_twists: starts[{m}] = {starts[m]}; expected 0 first, then "
                f"increasing, at most {n}"
            )
    for k in range(6):
        tw[k] = 0.0
    for k in range(3):
        acc[k] = 0.0
    for m in range(m_count):
        end = starts[m + 1] if m + 1 < m_count else n
        for k in range(6):
            g[k] = targets[m, k]
        for i in range(starts[m], end):
            for k in range(3):  # height, tilt x, tilt y: twist 2, 3, 4
                if fabs(acc[k]) > bands[k] and _sign(g[2 + k]) == _sign(acc[k]):
                    g[2 + k] = -g[2 + k]
            moving = False
            for k in range(6):
                tw[k] = tw[k] + (g[k] - tw[k]) * smooth
                if g[k] != 0.0:
                    moving = True
            if not moving and _below(tw, deadband):
                for k in range(6):
                    tw[k] = 0.0
            for k in range(6):
                out[i, k] = tw[k]
            for k in range(3):
                acc[k] = acc[k] + tw[2 + k] * dt
