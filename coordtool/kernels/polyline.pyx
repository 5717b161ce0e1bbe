# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""A growing piecewise-linear curve indexed by progress s, with windowed projection (eq. 15)."""

import numpy as np

from libc.math cimport sqrt

from coordtool.kernels.rows cimport BLOCK_MASK, BLOCK_SHIFT, RowTable
from coordtool.kernels.checks cimport need_index, need_size, take_pose


cdef class Projection:
    """Where a point projects on a polyline: segment k, fraction alpha, progress s."""

    def __init__(self, Py_ssize_t k, double alpha, double s, double dist2):
        self.k, self.alpha, self.s, self.dist2 = k, alpha, s, dist2


cdef class Polyline:
    """Nodes y_i (already weighted, so plain Euclidean distance is eq. 15's) at progress s_i.

    Projection is onto the segments, not only the nodes, and only within a window of
    segments around the previous result, so that it cannot jump to another part of a
    self-crossing path and costs O(window) per call, not O(length). The segments' squared
    lengths are kept as nodes are appended; their vectors y_{i+1} - y_i are formed as the
    window is searched (the same numbers: 8 bytes a coordinate a node less to hold).

    Node indices are global (0 = first node ever appended). Nodes before the mark set by
    release_before may be dropped, so memory follows the span still in use.
    """

    def __init__(self, Py_ssize_t width, Py_ssize_t window_back, Py_ssize_t window_ahead):
        if width < 1 or window_back < 0 or window_ahead < 0:
            raise ValueError(
                f"Polyline: width {width}, window_back {window_back}, window_ahead "
                f"{window_ahead}; expected width >= 1 and windows >= 0"
            )
        self.width, self.window_back, self.window_ahead = width, window_back, window_ahead
        # row i of _dd is segment i -> i + 1, filled when node i + 1 arrives
        self._s = RowTable(1)
        self._y = RowTable(width)
        self._dd = RowTable(2)  # |d_i|^2 and 1 / |d_i|^2 (0 for a zero-length segment)

    cdef void append_ptr(self, double s, const double* y) except *:
        cdef Py_ssize_t j, k = self._s.n
        cdef double dj, dd = 0.0
        cdef double* d
        cdef double* prev
        self._s.append_row()[0] = s
        cdef double* row = self._y.append_row()
        self._dd.append_row()
        for j in range(self.width):
            row[j] = y[j]
        if k > 0:
            prev = self._y.at(k - 1)
            for j in range(self.width):
                dj = y[j] - prev[j]
                dd += dj * dj
            d = self._dd.at(k - 1)
            d[0] = dd
            d[1] = 1.0 / dd if dd > 0.0 else 0.0

    def append(self, double s, const double[::1] y):
        """Append a node at progress s (non-decreasing) with weighted coordinates y."""
        need_size(y.shape[0], self.width, "Polyline.append", "y")
        self.append_ptr(s, &y[0])

    cpdef void release_before(self, Py_ssize_t k):
        """Nodes before global index k will not be asked for again and may be dropped."""
        self._s.release_before(k)
        self._y.release_before(k)
        self._dd.release_before(k)

    def __len__(self):
        return self._s.n

    @property
    def start(self):
        """Global index of the first node kept."""
        return self._s.start

    @property
    def capacity(self):
        """Nodes the kept blocks hold."""
        return self._s.capacity

    @property
    def s(self):
        """(n,) progress of the nodes kept, from global index `start`."""
        return self._s.view[:, 0]

    @property
    def y(self):
        """(n, width) weighted coordinates of the nodes kept."""
        return self._y.view

    cdef Projection project_ptr(self, const double* y, Py_ssize_t k_prev, double tie_tol):
        cdef ProjC c
        self.project_c(y, k_prev, tie_tol, &c)
        return Projection(c.k, c.alpha, c.s, c.dist2)

    cdef int project_c(self, const double* y, Py_ssize_t k_prev, double tie_tol,
                       ProjC* out) except -1:
        """project() into a struct (no Python object): the compiled loop's route."""
        cdef Py_ssize_t n_seg = self._s.n - 1, lo, hi, i, j, w = self.width, best, end
        cdef double num, rr, a, e, d2, lowest, best_a = 0.0, best_d2 = 0.0
        cdef double* yi
        cdef double* yn
        cdef double* ddi
        if n_seg < 0:
            raise ValueError("Polyline.project: the polyline has no node")
        if n_seg == 0:
            d2 = 0.0
            yi = self._y.at(0)
            for j in range(w):
                e = yi[j] - y[j]
                d2 += e * e
            out.k, out.alpha, out.s, out.dist2 = 0, 0.0, self._s.at(0)[0], d2
            return 0
        # a previous projection is a segment: a window beyond the last would read past it
        need_index(k_prev, 0, n_seg, "Polyline.project", "k_prev")
        # released nodes are not searched: a window that would start before them starts
        # at the first kept segment
        lo = max(self._s.start, k_prev - self.window_back)
        hi = max(lo + 1, min(n_seg, k_prev + self.window_ahead + 1))
        lowest = 1e300
        best = i = lo
        while i < hi:  # the window's rows block by block: contiguous within a block
            end = min(hi, ((i >> BLOCK_SHIFT) + 1) << BLOCK_SHIFT)
            yi, ddi = self._y.at(i), self._dd.at(i)
            while i < end:
                # node i + 1 (there is one: i < n_seg) is in the next block after a block's last
                yn = yi + w if (i + 1) & BLOCK_MASK else self._y.at(i + 1)
                if w == 12:  # poses
                    terms12(y, yi, yn, &num, &rr)
                elif w == 2:  # the base's r_b
                    num = 0.0
                    rr = 0.0
                    e = y[0] - yi[0]
                    num += e * (yn[0] - yi[0])
                    rr += e * e
                    e = y[1] - yi[1]
                    num += e * (yn[1] - yi[1])
                    rr += e * e
                else:
                    num = 0.0
                    rr = 0.0
                    for j in range(w):
                        e = y[j] - yi[j]
                        num += e * (yn[j] - yi[j])
                        rr += e * e
                a = num * ddi[1]
                a = 0.0 if a < 0.0 else (1.0 if a > 1.0 else a)
                # |rel - alpha d|^2 without forming the difference
                d2 = rr - a * (2.0 * num - a * ddi[0])
                # the furthest point within tie_tol of the lowest: best is at or after the
                # lowest's first index, so the candidates before a new lowest drop out
                if d2 < lowest:
                    lowest = d2
                    best, best_a, best_d2 = i, a, d2
                elif d2 <= lowest + tie_tol or i == lo:  # lo: a window of NaNs gives lo
                    best, best_a, best_d2 = i, a, d2
                yi += w
                ddi += 2
                i += 1
        cdef double s0 = self._s.at(best)[0], s1 = self._s.at(best + 1)[0]
        out.k, out.alpha, out.s, out.dist2 = best, best_a, s0 + best_a * (s1 - s0), best_d2
        return 0

    def project(self, const double[::1] y, Py_ssize_t k_prev, double tie_tol=1e-12):
        """Closest point to y on segments [k_prev - back, k_prev + ahead] (global indices).

        Among points equally close (within tie_tol in squared distance, e.g. a subsystem
        that the plan keeps still over a stretch of s) the furthest along is taken, so a
        subsystem that need not move does not hold the other back.

        Args:
            y: (width,) weighted coordinates of the measured output.
            k_prev: segment of the previous projection.
        """
        need_size(y.shape[0], self.width, "Polyline.project", "y")
        return self.project_ptr(&y[0], k_prev, tie_tol)

    def project_pose(self, const double[:] p, const double[:, :] R, double w_pos,
                     double w_rot, Py_ssize_t k_prev):
        """project() of the pose (p (3,), R (3, 3)) embedded as by pose_embedding."""
        cdef double buf[12]
        cdef double P[3]
        cdef double M[9]
        _pose_arrays(p, R, P, M, self.width, "Polyline.project_pose")
        embed_pose(P, M, w_pos, w_rot, buf)
        return self.project_ptr(buf, k_prev, 1e-12)

    def node_dist2(self, const double[:] p, const double[:, :] R, double w_pos, double w_rot,
                   Py_ssize_t k):
        """Squared distance of the pose (p (3,), R (3, 3)), embedded, to node k."""
        cdef double buf[12]
        cdef double P[3]
        cdef double M[9]
        _pose_arrays(p, R, P, M, self.width, "Polyline.node_dist2")
        need_index(k, self._y.start, self._y.n, "Polyline.node_dist2", "k")
        embed_pose(P, M, w_pos, w_rot, buf)
        return self.node_dist2_ptr(buf, k)

    cdef double node_dist2_ptr(self, const double* y, Py_ssize_t k) noexcept:
        """Squared distance of y (width) to node k (kept: the caller checks)."""
        cdef double* yk = self._y.at(k)
        cdef double e, d2 = 0.0
        cdef Py_ssize_t j
        for j in range(self.width):
            e = y[j] - yk[j]
            d2 += e * e
        return d2

    cpdef tuple locate(self, double s):
        """Segment k (global) and fraction alpha at progress s (clamped to the kept ends)."""
        cdef double alpha
        cdef Py_ssize_t k = self.locate_c(s, &alpha)
        return k, alpha

    cdef Py_ssize_t locate_c(self, double s, double* alpha) except -1:
        """locate() without a tuple: returns k, sets alpha."""
        cdef RowTable S = self._s
        cdef Py_ssize_t first = S.start, last = S.n - 1, lo, hi, mid, k
        cdef double span, s_k
        if last < 0:
            raise ValueError("Polyline.locate: the polyline has no node")
        if last == first or s <= S.at(first)[0]:
            alpha[0] = 0.0
            return first
        if s >= S.at(last)[0]:
            alpha[0] = 1.0
            return last - 1
        lo, hi = first, last + 1  # first index with S > s (searchsorted, side="right")
        while lo < hi:
            mid = (lo + hi) // 2
            if S.at(mid)[0] <= s:
                lo = mid + 1
            else:
                hi = mid
        k = min(lo - 1, last - 1)
        s_k = S.at(k)[0]
        span = S.at(k + 1)[0] - s_k
        alpha[0] = (s - s_k) / span if span > 0.0 else 0.0
        return k

    cpdef double s_at(self, Py_ssize_t k):
        """Progress of node k (global index)."""
        need_index(k, self._s.start, self._s.n, "Polyline.s_at", "k")
        return self._s.at(k)[0]


cdef extern from *:
    """
    /* (y - y_i) . d_i and |y - y_i|^2 for width 12, d_i = y_n - y_i (the next node's
       coordinates less these), as four interleaved partial sums (j mod 4) added pairwise
       at the end: two SSE2 lanes each hold two of them, so both forms add the same
       numbers in the same order (the same result, bit for bit). */
    #if defined(__SSE2__)
    #include <emmintrin.h>
    static inline void coordtool_terms12(const double* y, const double* yi, const double* yn,
                                         double* num, double* rr) {
        __m128d a01 = _mm_setzero_pd(), a23 = _mm_setzero_pd();
        __m128d b01 = _mm_setzero_pd(), b23 = _mm_setzero_pd();
        double a[4], b[4];
        for (int j = 0; j < 12; j += 4) {
            __m128d i01 = _mm_loadu_pd(yi + j), i23 = _mm_loadu_pd(yi + j + 2);
            __m128d e01 = _mm_sub_pd(_mm_loadu_pd(y + j), i01);
            __m128d e23 = _mm_sub_pd(_mm_loadu_pd(y + j + 2), i23);
            a01 = _mm_add_pd(a01, _mm_mul_pd(e01, _mm_sub_pd(_mm_loadu_pd(yn + j), i01)));
            a23 = _mm_add_pd(a23, _mm_mul_pd(e23, _mm_sub_pd(_mm_loadu_pd(yn + j + 2), i23)));
            b01 = _mm_add_pd(b01, _mm_mul_pd(e01, e01));
            b23 = _mm_add_pd(b23, _mm_mul_pd(e23, e23));
        }
        _mm_storeu_pd(a, a01); _mm_storeu_pd(a + 2, a23);
        _mm_storeu_pd(b, b01); _mm_storeu_pd(b + 2, b23);
        *num = (a[0] + a[1]) + (a[2] + a[3]);
        *rr = (b[0] + b[1]) + (b[2] + b[3]);
    }
    #else
    static inline void coordtool_terms12(const double* y, const double* yi, const double* yn,
                                         double* num, double* rr) {
        double a[4] = {0.0, 0.0, 0.0, 0.0}, b[4] = {0.0, 0.0, 0.0, 0.0};
        for (int j = 0; j < 12; j += 4) {
            for (int l = 0; l < 4; ++l) {
                double e = y[j + l] - yi[j + l];
                a[l] += e * (yn[j + l] - yi[j + l]);
                b[l] += e * e;
            }
        }
        *num = (a[0] + a[1]) + (a[2] + a[3]);
        *rr = (b[0] + b[1]) + (b[2] + b[3]);
    }
    #endif
    """
    void terms12 "coordtool_terms12" (const double* y, const double* yi, const double* yn,
                                      double* num, double* rr) noexcept nogil


cdef inline int _pose_arrays(const double[:] p, const double[:, :] R, double* P, double* M,
                             Py_ssize_t width, str where) except -1:
    """p (3,) and R (3, 3) into P, M, for a polyline of poses (width 12)."""
    if width != 12:
        raise ValueError(f"{where}: a polyline of width {width} holds no poses (width 12)")
    return take_pose(p, R, P, M, where)


cdef void embed_pose(const double* p, const double* R, double w_pos, double w_rot,
                     double* out) noexcept:
    """A pose as a Euclidean vector (12): sqrt(w_pos) p, sqrt(w_rot / 2) vec(R)."""
    cdef double a = sqrt(w_pos), b = sqrt(0.5 * w_rot)
    cdef int i
    for i in range(3):
        out[i] = a * p[i]
    for i in range(9):
        out[3 + i] = b * R[i]
