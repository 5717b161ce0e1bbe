# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""core.contour.PathTracker's arithmetic: the Python loop's update and the compiled loop's."""

from libc.math cimport sqrt

from coordtool.kernels.checks cimport need_index, take_pose
from coordtool.kernels.path cimport DesiredPath
from coordtool.kernels.polyline cimport Polyline, ProjC, embed_pose


cdef class Tracker:
    """The contour tracker of core.contour.PathTracker (its docstring tells the windows).

    The one implementation: PathTracker is this class, and the compiled loop (loop.pyx)
    steps the ClosedLoop's own tracker through update_ptr.
    """

    def __init__(self, DesiredPath path, double w_rot, double lag_tol_m):
        """path: the desired path; w_rot: the rotation's weight (rho^2); lag_tol_m [m]."""
        self.path, self.line = path, path.polyline
        self.w_rot, self.lag_tol_m = w_rot, lag_tol_m
        self.k = self.k_front = 0

    def update(self, const double[:] p, const double[:, :] R, double t_s):
        """Contour error [m], progress s [m] and lag [s] of the pose (p (3,), R (3, 3)) at t_s."""
        cdef double P[3]
        cdef double M[9]
        cdef double contour, s_ee, lag
        take_pose(p, R, P, M, "PathTracker.update")
        self.update_ptr(P, M, t_s, &contour, &s_ee, &lag)
        return contour, s_ee, lag

    cdef int update_ptr(self, const double* p, const double* R, double t, double* contour,
                        double* s_ee, double* lag) except -1:
        """update() of the pose (p (3), R (9) row-major) into contour, s_ee and lag."""
        cdef Polyline line = self.line
        cdef double y[12]
        cdef double P[3]
        cdef ProjC proj, other
        cdef Py_ssize_t back = line.window_back, ahead = line.window_ahead
        cdef Py_ssize_t last = line._s.n - 1, seg, node, k, i
        cdef double alpha, s, d, acc = 0.0
        cdef bint outside
        # the furthest segment's node is read below: it must not have been released
        need_index(self.k_front, line._s.start, line._s.n, "PathTracker.update", "k_front")
        embed_pose(p, R, 1.0, self.w_rot, y)
        line.project_c(y, self.k, 1e-12, &proj)
        # the windows at the furthest segment reached and at the path's end, where the
        # followed one does not cover them and their own node is nearer than its result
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
        # the lag is read lag_tol_m further along the path: an end-effector a few microns
        # short of a hold point is at the hold, not one whole hold behind the operator
        s = proj.s + self.lag_tol_m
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
