# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The operator's desired end-effector path: twists integrated in time, indexed by progress s."""

import numpy as np

from libc.math cimport sqrt

from coordtool.kernels.polyline cimport Polyline, embed_pose
from coordtool.kernels.rows cimport RowTable
from coordtool.kernels.so3 cimport exp3, mat3_mul, slerp
from coordtool.kernels.checks cimport need_index, need_shape, need_size

cdef enum:
    _T_ARRIVE = 12  # node row: p (3) | R (9) | t_arrive | t_depart
    _T_DEPART = 13
    _WIDTH = 14


cdef class DesiredPath:
    """r_d: the desired end-effector pose, integrated from world-aligned twists.

    Over a step dt with twist [v; omega] held: p += v dt, R = exp(omega dt) R (world-frame
    angular velocity). Progress s grows by the generalised arc length. A node is kept only
    when s grows, so an operator's hold collapses to one point of the path.

    Per node (global index k): s, p (3), R (3x3), t_arrive_s, t_depart_s (last time the
    desired pose was at that node: during a hold it is the time the hold ends). Nodes
    before the mark of release_before may be dropped.
    """

    def __init__(self, const double[:, :] T_world_ee, double t0_s, double rho_m,
                 Py_ssize_t window_back=50, Py_ssize_t window_ahead=400):
        cdef int i, j
        need_shape(T_world_ee.shape[0], T_world_ee.shape[1], 4, 4, "DesiredPath", "T_world_ee")
        self.rho_m, self._w_rot = rho_m, rho_m * rho_m
        for i in range(3):
            self._p[i] = T_world_ee[i, 3]
            for j in range(3):
                self._R[3 * i + j] = T_world_ee[i, j]
        self.s = 0.0
        self.t_s = t0_s
        self._nodes = RowTable(_WIDTH)
        self.polyline = Polyline(12, window_back, window_ahead)
        self._append_node()

    cdef void _append_node(self) except *:
        cdef double* row = self._nodes.append_row()
        cdef double y[12]
        cdef int i
        for i in range(3):
            row[i] = self._p[i]
        for i in range(9):
            row[3 + i] = self._R[i]
        row[_T_ARRIVE] = row[_T_DEPART] = self.t_s
        embed_pose(self._p, self._R, 1.0, self._w_rot, y)
        self.polyline.append_ptr(self.s, y)

    cpdef bint advance(self, const double[::1] twist, double dt) except -1:
        """Integrate one step of the held twist (6,); True when a new node was added."""
        need_size(twist.shape[0], 6, "DesiredPath.advance", "twist")
        return self.advance_ptr(&twist[0], dt)

    cdef bint advance_ptr(self, const double* twist, double dt) except -1:
        """advance() of the twist (6) at a pointer."""
        cdef double v2 = twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2]
        cdef double w2 = twist[3] * twist[3] + twist[4] * twist[4] + twist[5] * twist[5]
        cdef double ds = sqrt(v2 + self.rho_m * self.rho_m * w2) * dt
        cdef double w[3]
        cdef double E[9]
        cdef double R0[9]
        cdef int i
        self.t_s += dt
        if ds <= 0.0:
            self._nodes.at(self._nodes.n - 1)[_T_DEPART] = self.t_s
            return False
        for i in range(3):
            self._p[i] = self._p[i] + twist[i] * dt
            w[i] = twist[3 + i] * dt
        for i in range(9):
            R0[i] = self._R[i]
        exp3(w, E)
        mat3_mul(E, R0, self._R)
        self.s += ds
        self._append_node()
        return True

    def advance_rows(self, const double[:, ::1] twists, double dt, double[:, ::1] p,
                     double[:, :, ::1] R, Py_ssize_t first_step, Py_ssize_t release_every,
                     Py_ssize_t keep):
        """Steps first_step.. of the time reference, one per twist: each step's newest
        pose into p[i] (3,) and R[i] (3, 3), then advance(twists[i] (6,), dt).

        After step k with k % release_every == release_every - 1, the nodes before the
        last `keep` are released (release_before(len(self) - keep)): what a Python loop of
        the p and R properties, advance and that rule gives, bit for bit.
        """
        cdef Py_ssize_t n = twists.shape[0], i, j, k
        need_shape(twists.shape[0], twists.shape[1], n, 6, "DesiredPath.advance_rows", "twists")
        need_shape(p.shape[0], p.shape[1], n, 3, "DesiredPath.advance_rows", "p")
        need_shape(R.shape[0], R.shape[1], n, 3, "DesiredPath.advance_rows", "R")
        need_size(R.shape[2], 3, "DesiredPath.advance_rows", "R's rows")
        if release_every < 1 or keep < 1 or first_step < 0:
            raise ValueError(
                f"DesiredPath.advance_rows: first_step = {first_step}, release_every = "
                f"{release_every}, keep = {keep}; expected >= 0, >= 1 and >= 1"
            )
        for i in range(n):
            for j in range(3):
                p[i, j] = self._p[j]
                R[i, j, 0] = self._R[3 * j]
                R[i, j, 1] = self._R[3 * j + 1]
                R[i, j, 2] = self._R[3 * j + 2]
            self.advance_ptr(&twists[i, 0], dt)
            k = first_step + i
            if k % release_every == release_every - 1:
                self.release_before(self._nodes.n - keep)

    cpdef void release_before(self, Py_ssize_t k):
        """Nodes before k will not be asked for again (their memory may be reused)."""
        self._nodes.release_before(k)
        self.polyline.release_before(k)

    def __len__(self):
        return self._nodes.n

    @property
    def p(self):
        """(3,) the newest desired position (world) [m], a copy."""
        return np.array([self._p[0], self._p[1], self._p[2]])

    @property
    def R(self):
        """(3, 3) the newest desired orientation (world), a copy."""
        out = np.empty((3, 3))
        cdef double[:, ::1] o = out
        cdef int i, j
        for i in range(3):
            for j in range(3):
                o[i, j] = self._R[3 * i + j]
        return out

    @property
    def length(self):
        """Total progress s of the path so far [m]."""
        return self.s

    cdef void pose_ptr(self, Py_ssize_t k, double alpha, double* p, double* R) noexcept:
        cdef double* node = self._nodes.at(k)
        cdef int i
        if alpha <= 0.0 or k + 1 >= self._nodes.n:
            for i in range(3):
                p[i] = node[i]
            for i in range(9):
                R[i] = node[3 + i]
            return
        self.position_ptr(k, alpha, p)
        slerp(&node[3], &self._nodes.at(k + 1)[3], alpha, R)

    def pose_at(self, Py_ssize_t k, double alpha):
        """Desired (p (3,), R (3, 3)) at fraction alpha of segment k."""
        self._need_node(k, "DesiredPath.pose_at")
        p = np.empty(3)
        R = np.empty((3, 3))
        cdef double[::1] pv = p
        cdef double[:, ::1] Rv = R
        self.pose_ptr(k, alpha, &pv[0], &Rv[0, 0])
        return p, R

    cpdef double distance_to(self, Py_ssize_t k, double alpha, const double[:] p):
        """|p - desired position at fraction alpha of segment k| [m], for p (3,)."""
        cdef double P[3]
        cdef double d, acc = 0.0
        cdef int i
        self._need_node(k, "DesiredPath.distance_to")
        need_size(p.shape[0], 3, "DesiredPath.distance_to", "p")
        self.position_ptr(k, alpha, P)
        for i in range(3):
            d = P[i] - p[i]
            acc += d * d
        return sqrt(acc)

    cdef void position_ptr(self, Py_ssize_t k, double alpha, double* P) noexcept:
        cdef double* node = self._nodes.at(k)
        cdef double* nxt
        cdef int i
        if alpha <= 0.0 or k + 1 >= self._nodes.n:
            for i in range(3):
                P[i] = node[i]
            return
        nxt = self._nodes.at(k + 1)
        for i in range(3):
            P[i] = node[i] + alpha * (nxt[i] - node[i])

    cpdef double depart_time(self, Py_ssize_t k, double alpha):
        """Last time [s] the desired pose was at fraction alpha of segment k."""
        self._need_node(k, "DesiredPath.depart_time")
        cdef double t_depart = self._nodes.at(k)[_T_DEPART]
        if alpha <= 0.0 or k + 1 >= self._nodes.n:
            return t_depart
        return t_depart + alpha * (self._nodes.at(k + 1)[_T_ARRIVE] - t_depart)

    cdef int _need_node(self, Py_ssize_t k, str where) except -1:
        """k is a node still kept."""
        return need_index(k, self._nodes.start, self._nodes.n, where, "k")
