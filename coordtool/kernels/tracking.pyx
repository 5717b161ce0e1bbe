# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""core.contour.PathTracker's update at pointers, for the compiled loop (loop.pyx)."""

from libc.math cimport sqrt

from coordtool.kernels.path cimport DesiredPath
from coordtool.kernels.polyline cimport Polyline, ProjC, embed_pose


cdef class Tracker:
    """PathTracker (core/contour.py tells the windows) from its first update."""

    def __init__(self, DesiredPath path, double w_rot, double lag_tol):
        """path: the desired path; w_rot, lag_tol: the PathTracker's."""
        self.path, self.line = path, path.polyline
        self.w_rot, self.lag_tol = w_rot, lag_tol
        self.k = self.k_front = 0

    cdef int update(self, const double* p, const double* R, double t, double* contour,
                    double* s_ee, double* lag) except -1:
        """PathTracker.update: contour error, progress and lag of the pose (p, R) at t."""
        cdef Polyline line = self.line
        cdef double y[12]
        cdef double P[3]
        cdef ProjC proj, other
        cdef Py_ssize_t back = line.window_back, ahead = line.window_ahead
        cdef Py_ssize_t last = line._s.n - 1, seg, node, k, i
        cdef double alpha, s, d, acc = 0.0
        cdef bint outside
        embed_pose(p, R, 1.0, self.w_rot, y)
        line.project_c(y, self.k, 1e-12, &proj)
        for i in range(2):
            if i == 0:
                seg = node = self.k_front
            else:
                seg, node = max(0, last - 1 - ahead), last
            outside = seg - back > self.k + ahead or seg + ahead < self.k - back
            if outside and line.node_dist2_ptr(y, node) < proj.dist2:
                line.project_c(y, seg, 1e-12, &other)
                if other.dist2 < proj.dist2:
                    proj = other
        self.k = proj.k
        if proj.k > self.k_front:
            self.k_front = proj.k
        s = proj.s + self.lag_tol
        if self.path.s < s:
            s = self.path.s
        k = line.locate_c(s, &alpha)
        if alpha >= 1.0:  # the end of segment k is node k + 1, which may be a hold
            k, alpha = k + 1, 0.0
        d = t - self.path.depart_time(k, alpha)
        lag[0] = d if d > 0.0 else 0.0
        self.path.position_ptr(proj.k, proj.alpha, P)
        for i in range(3):
            d = P[i] - p[i]
            acc += d * d
        contour[0] = sqrt(acc)
        s_ee[0] = proj.s
        return 0

