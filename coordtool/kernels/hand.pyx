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


cdef class Hand:
    """The hand over `samples` samples, segment m over samples starts[m]..: resumable.

    Per sample, the segment's target (a copy, changed in place) turns back where the
    integrated height or tilt (twist[2], [3], [4] times dt, summed) is beyond its band
    (bands[0], [1], [2]) and the target pushes further; twist += (target - twist) *
    smooth; a zero target and |twist| < deadband make the twist zero. run() gives the
    next samples; copy() keeps where the hand is, to run on from there again.
    """

    cdef const long long[::1] _starts
    cdef const double[:, ::1] _targets
    cdef double _smooth, _dt, _deadband
    cdef double _bands[3]
    cdef double _g[6]
    cdef double _tw[6]
    cdef double _acc[3]
    cdef readonly Py_ssize_t i, samples
    cdef Py_ssize_t _m  # the segment of the last sample taken (-1 before the first)

    def __init__(self, const long long[::1] starts, const double[:, ::1] targets,
                 Py_ssize_t samples, double smooth, double dt, const double[::1] bands,
                 double deadband):
        cdef Py_ssize_t m_count = starts.shape[0], m
        cdef int k
        need_shape(targets.shape[0], targets.shape[1], m_count, 6, "Hand", "targets")
        need_size(bands.shape[0], 3, "Hand", "bands")
        if m_count == 0 and samples:
            raise ValueError(f"Hand: no segment for {samples} samples")
        for m in range(m_count):
            if (starts[m] < (starts[m - 1] if m else 0) or starts[m] > samples
                    or (m == 0 and starts[0])):
                raise ValueError(
                    f"Hand: starts[{m}] = {starts[m]}; expected 0 first, then "
                    f"increasing, at most {samples}"
                )
        self._starts, self._targets, self.samples = starts, targets, samples
        self._smooth, self._dt, self._deadband = smooth, dt, deadband
        for k in range(3):
            self._bands[k] = bands[k]
            self._acc[k] = 0.0
        for k in range(6):
            self._tw[k] = 0.0
            self._g[k] = 0.0
        self.i, self._m = 0, -1

    def copy(self):
        """A hand where this one is (the segments shared: they are not changed)."""
        cdef Hand h = Hand.__new__(Hand)
        h._starts, h._targets, h.samples = self._starts, self._targets, self.samples
        h._smooth, h._dt, h._deadband = self._smooth, self._dt, self._deadband
        h._bands = self._bands
        h._g = self._g
        h._tw = self._tw
        h._acc = self._acc
        h.i, h._m = self.i, self._m
        return h

    def run(self, double[:, ::1] out):
        """out[j] (6,): the twist of sample i + j, for the out.shape[0] next samples."""
        cdef Py_ssize_t n = out.shape[0], m_count = self._starts.shape[0], r, m = self._m
        cdef int k
        cdef bint moving
        cdef double* g = self._g
        cdef double* tw = self._tw
        cdef double* acc = self._acc
        need_size(out.shape[1], 6, "Hand.run", "out's rows")
        if n > self.samples - self.i:
            raise ValueError(
                f"Hand.run: {n} samples from {self.i}; expected at most {self.samples - self.i}"
            )
        for r in range(n):
            while m + 1 < m_count and self._starts[m + 1] <= self.i:  # a segment starts
                m += 1
                for k in range(6):
                    g[k] = self._targets[m, k]
            for k in range(3):  # height, tilt x, tilt y: twist 2, 3, 4
                if fabs(acc[k]) > self._bands[k] and _sign(g[2 + k]) == _sign(acc[k]):
                    g[2 + k] = -g[2 + k]
            moving = False
            for k in range(6):
                tw[k] = tw[k] + (g[k] - tw[k]) * self._smooth
                if g[k] != 0.0:
                    moving = True
            if not moving and _below(tw, self._deadband):
                for k in range(6):
                    tw[k] = 0.0
            for k in range(6):
                out[r, k] = tw[k]
            for k in range(3):
                acc[k] = acc[k] + tw[2 + k] * self._dt
            self.i += 1
        self._m = m

