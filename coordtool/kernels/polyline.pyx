# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""A growing piecewise-linear curve indexed by progress s, with windowed projection (eq. 15)."""

import numpy as np

from libc.math cimport sqrt


cdef class Projection:
    """Where a point projects on a polyline: segment k, fraction alpha, progress s."""

    cdef readonly Py_ssize_t k
    cdef readonly double alpha, s, dist2

    def __init__(self, Py_ssize_t k, double alpha, double s, double dist2):
        self.k, self.alpha, self.s, self.dist2 = k, alpha, s, dist2


cdef class Polyline:
    """Nodes y_i (already weighted, so plain Euclidean distance is eq. 15's) at progress s_i.

    Projection is onto the segments, not only the nodes, and only within a window of
    segments around the previous result, so that it cannot jump to another part of a
    self-crossing path and costs O(window) per call, not O(length). Segment vectors and
    their squared lengths are kept as nodes are appended, so a call does no setup.

    Node indices are global (0 = first node ever appended). Nodes before the mark set by
    release_before may be dropped when the buffers would otherwise grow, so memory is
    bounded by the span still in use, not by the length of the session.
    """

    cdef readonly Py_ssize_t window_back, window_ahead, width, start
    cdef Py_ssize_t _n, _keep
    cdef object _s_buf, _y_buf, _d_buf, _dd_buf, _dist_buf, _alpha_buf
    cdef double[::1] _s, _dist, _alpha
    cdef double[:, ::1] _y, _d, _dd

    def __init__(self, Py_ssize_t width, Py_ssize_t window_back, Py_ssize_t window_ahead,
                 Py_ssize_t capacity=1024):
        self.width, self.window_back, self.window_ahead = width, window_back, window_ahead
        self.start = self._keep = self._n = 0
        self._bind(np.empty(capacity), np.empty((capacity, width)),
                   np.empty((capacity, width)), np.empty((capacity, 2)))
        self._dist_buf = np.empty(window_back + window_ahead + 1)
        self._alpha_buf = np.empty(window_back + window_ahead + 1)
        self._dist, self._alpha = self._dist_buf, self._alpha_buf

    cdef void _bind(self, s, y, d, dd):
        self._s_buf, self._y_buf, self._d_buf, self._dd_buf = s, y, d, dd
        self._s, self._y, self._d, self._dd = s, y, d, dd

    cdef void _make_room(self):
        cdef Py_ssize_t used = self._n - self.start, cap = self._s.shape[0]
        cdef Py_ssize_t drop = self._keep - self.start
        if used < cap:
            return
        if 2 * drop >= cap:  # at least half is released: slide the live part to the front
            for buf in (self._s_buf, self._y_buf, self._d_buf, self._dd_buf):
                buf[: used - drop] = buf[drop:used]
            self.start += drop
            return
        grown = []
        for buf in (self._s_buf, self._y_buf, self._d_buf, self._dd_buf):
            new = np.empty((2 * cap,) + buf.shape[1:])
            new[:used] = buf[:used]
            grown.append(new)
        self._bind(grown[0], grown[1], grown[2], grown[3])

    cpdef void append(self, double s, const double[::1] y):
        """Append a node at progress s (non-decreasing) with weighted coordinates y."""
        self._make_room()
        cdef Py_ssize_t r = self._n - self.start, j
        cdef double dj, dd = 0.0
        self._s[r] = s
        for j in range(self.width):
            self._y[r, j] = y[j]
        if r > 0:
            for j in range(self.width):
                dj = y[j] - self._y[r - 1, j]
                self._d[r - 1, j] = dj
                dd += dj * dj
            self._dd[r - 1, 0] = dd
            self._dd[r - 1, 1] = 1.0 / dd if dd > 0.0 else 0.0
        self._n += 1

    def release_before(self, Py_ssize_t k):
        """Nodes before global index k will not be asked for again and may be dropped."""
        if k > self._keep:
            self._keep = min(k, self._n - 1)

    def __len__(self):
        return self._n

    @property
    def s(self):
        """(n,) progress of the nodes kept, from global index `start`."""
        return self._s_buf[: self._n - self.start]

    @property
    def y(self):
        """(n, width) weighted coordinates of the nodes kept."""
        return self._y_buf[: self._n - self.start]

    cpdef Projection project(self, const double[::1] y, Py_ssize_t k_prev, double tie_tol=1e-12):
        """Closest point to y on segments [k_prev - back, k_prev + ahead] (global indices).

        Among points equally close (within tie_tol in squared distance, e.g. a subsystem
        that the plan keeps still over a stretch of s) the furthest along is taken, so a
        subsystem that need not move does not hold the other back.

        Args:
            y: (width,) weighted coordinates of the measured output.
            k_prev: segment of the previous projection.
        """
        cdef Py_ssize_t n_seg = self._n - 1, lo, hi, i, j, r, w = self.width, best
        cdef double num, rr, a, e, d2, lowest
        if n_seg == 0:
            d2 = 0.0
            for j in range(w):
                e = self._y[0, j] - y[j]
                d2 += e * e
            return Projection(0, 0.0, self._s[0], d2)
        lo = max(self.start, k_prev - self.window_back)
        hi = min(n_seg, k_prev + self.window_ahead + 1)
        lowest = 1e300
        for i in range(lo, hi):
            r = i - self.start
            num = 0.0
            rr = 0.0
            for j in range(w):
                e = y[j] - self._y[r, j]
                num += e * self._d[r, j]
                rr += e * e
            a = num * self._dd[r, 1]
            a = 0.0 if a < 0.0 else (1.0 if a > 1.0 else a)
            # |rel - alpha d|^2 without forming the difference
            d2 = rr - a * (2.0 * num - a * self._dd[r, 0])
            self._dist[i - lo] = d2
            self._alpha[i - lo] = a
            if d2 < lowest:
                lowest = d2
        best = lo
        for i in range(hi - 1, lo - 1, -1):
            if self._dist[i - lo] <= lowest + tie_tol:
                best = i
                break
        r = best - self.start
        a = self._alpha[best - lo]
        return Projection(best, a, self._s[r] + a * (self._s[r + 1] - self._s[r]),
                          self._dist[best - lo])

    def project_pose(self, const double[:] p, const double[:, :] R, double w_pos,
                     double w_rot, Py_ssize_t k_prev):
        """project() of the pose (p (3,), R (3, 3)) embedded as by pose_embedding."""
        cdef double buf[12]
        cdef double[::1] y = buf
        embed_pose(p, R, w_pos, w_rot, buf)
        return self.project(y, k_prev)

    def append_pose(self, double s, const double[:] p, const double[:, :] R,
                    double w_pos, double w_rot):
        """append() of the pose (p (3,), R (3, 3)) embedded as by pose_embedding."""
        cdef double buf[12]
        cdef double[::1] y = buf
        embed_pose(p, R, w_pos, w_rot, buf)
        self.append(s, y)

    cpdef tuple locate(self, double s):
        """Segment k (global) and fraction alpha at progress s (clamped to the kept ends)."""
        cdef Py_ssize_t n = self._n - self.start, lo, hi, mid, k
        cdef double span
        if n == 1 or s <= self._s[0]:
            return self.start, 0.0
        if s >= self._s[n - 1]:
            return self.start + n - 2, 1.0
        lo, hi = 0, n  # first index with S > s (searchsorted, side="right")
        while lo < hi:
            mid = (lo + hi) // 2
            if self._s[mid] <= s:
                lo = mid + 1
            else:
                hi = mid
        k = min(lo - 1, n - 2)
        span = self._s[k + 1] - self._s[k]
        return self.start + k, ((s - self._s[k]) / span if span > 0.0 else 0.0)

    cpdef double s_at(self, Py_ssize_t k):
        """Progress of node k (global index)."""
        return self._s[k - self.start]


cdef inline void embed_pose(const double[:] p, const double[:, :] R, double w_pos,
                            double w_rot, double* out) noexcept:
    cdef double a = sqrt(w_pos), b = sqrt(0.5 * w_rot)
    cdef int i, j
    for i in range(3):
        out[i] = a * p[i]
        for j in range(3):
            out[3 + 3 * i + j] = b * R[i, j]
