# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The plan's node table indexed by s (eq. 13-14) and its projections (eq. 15)."""

import numpy as np

from libc.math cimport fabs, sqrt

from coordtool.kernels.polyline cimport Polyline, ProjC, Projection, embed_pose
from coordtool.kernels.rows cimport RowTable
from coordtool.kernels.so3 cimport load_matrix, slerp
from coordtool.kernels.checks cimport MAX_U, need_shape, need_size

cdef double _S_ROUNDING_M = 1e-12  # far below any physical resolution of s


cdef class PlanPoint:
    """The plan at one progress s: references and feed-forward of both subsystems.

    Attributes:
        k: node index; the point lies at fraction alpha of the segment from node k.
        r_b: (2,) base reference [d_b, theta_b]; rdot_b: (2,) its velocity [v, omega].
        p_a, R_a: end-effector reference in the arm base frame; twist_a: (6,) its velocity.
        u_a: (n,) planned joint velocities (the plan's own null-space motion).
        q_a: (n,) the plan's joints there.
        sdot: the plan's nominal rate of progress ds/dt on this segment [m/s].
    """



cdef class PlanTable:
    """Per node: s, r_b = [d_b, theta_b] and rdot_b, the arm's pose in its base frame and
    its twist J_a u_a, and u_a; with the weighted polylines that s_b and s_a project on.

    The newest node is at rest until set_last_motion gives it the velocities with which
    the plan leaves it.
    """

    def __init__(self, Py_ssize_t n_joints, double w_d, double w_theta, double w_pos,
                 double w_rot, Py_ssize_t window_back, Py_ssize_t window_ahead,
                 const double[:, :] J_bu, double wheel_limit, const double[::1] qd_max,
                 const double[::1] q_min, const double[::1] q_max):
        if not 1 <= n_joints <= MAX_U - 2:
            raise ValueError(f"PlanTable: n_joints = {n_joints}; expected 1 to {MAX_U - 2}")
        need_shape(J_bu.shape[0], J_bu.shape[1], 2, 2, "PlanTable", "J_bu")
        need_size(qd_max.shape[0], n_joints, "PlanTable", "qd_max")
        need_size(q_min.shape[0], n_joints, "PlanTable", "q_min")
        need_size(q_max.shape[0], n_joints, "PlanTable", "q_max")
        self.n_joints = n_joints
        self._sqrt_wb0, self._sqrt_wb1 = sqrt(w_d), sqrt(w_theta)
        self._w_pos, self._w_rot = w_pos, w_rot
        self._nodes = RowTable(_U_A + 2 * n_joints + 1)
        self.base_line = Polyline(2, window_back, window_ahead)
        self.arm_line = Polyline(12, window_back, window_ahead)
        self._J_bu = np.array(J_bu, dtype=float)
        self._wheel_limit = wheel_limit
        self._qd_max = np.array(qd_max, dtype=float)
        self._q_min = np.array(q_min, dtype=float)
        self._q_max = np.array(q_max, dtype=float)

    def __len__(self):
        return self._nodes.n

    def append_node(self, double s, double d_b, double theta_b, const double[:, :] T_arm_ee,
                    const double[::1] q):
        """A node at progress s: base r_b = [d_b, theta_b], arm pose (4, 4) at joints q, at rest."""
        cdef double T[16]
        need_shape(T_arm_ee.shape[0], T_arm_ee.shape[1], 4, 4, "PlanTable.append_node", "T_arm_ee")
        need_size(q.shape[0], self.n_joints, "PlanTable.append_node", "q")
        load_matrix(T_arm_ee, T)
        self.append_node_ptr(s, d_b, theta_b, T, &q[0])

    cdef int append_node_ptr(self, double s, double d_b, double theta_b, const double* T_arm_ee,
                             const double* q) except -1:
        """append_node() of a row-major (4, 4) pose and n joints at pointers."""
        cdef Py_ssize_t i, j, n = self.n_joints
        cdef double y[12]
        cdef double* row = self._nodes.append_row()
        row[0], row[1] = d_b, theta_b
        for i in range(3):
            row[_P_A + i] = T_arm_ee[4 * i + 3]
            for j in range(3):
                row[_R_A + 3 * i + j] = T_arm_ee[4 * i + j]
        for i in range(_VEL, _U_A + n + 1):
            row[i] = 0.0
        for i in range(n):
            row[_U_A + n + 1 + i] = q[i]
        y[0], y[1] = self._sqrt_wb0 * d_b, self._sqrt_wb1 * theta_b
        self.base_line.append_ptr(s, y)
        embed_pose(&row[_P_A], &row[_R_A], self._w_pos, self._w_rot, y)
        self.arm_line.append_ptr(s, y)
        return 0

    def set_last_motion(self, const double[::1] u, const double[:, :] J_a, double[::1] q,
                        double dt, double sdot):
        """Move the nominal robot over dt as the ideal plant would; store how it left the node.

        The command u (2+n) is saturated uniformly per subsystem (wheels to the wheel
        speed limit, joints to theirs), q (n) advances and stops at the joint limits, and
        the newest node gets rdot_b = J_b^u u_b, the joint velocities actually taken u_a,
        their twist J_a u_a and ds/dt = sdot: a plan the robot can follow, and which is
        the ideal plant's motion under the nominal controller (eq. 11-12).

        Returns:
            (v [m/s], omega [rad/s]) of the base.
        """
        cdef Py_ssize_t n = self.n_joints
        cdef str where = "PlanTable.set_last_motion"
        cdef double Ja[6 * MAX_U]
        cdef double v, omega
        self._need_nodes(where)
        need_size(u.shape[0], n + 2, where, "u")
        need_shape(J_a.shape[0], J_a.shape[1], 6, n, where, "J_a")
        need_size(q.shape[0], n, where, "q")
        load_matrix(J_a, Ja)
        self.set_last_motion_ptr(&u[0], Ja, &q[0], dt, sdot, &v, &omega)
        return v, omega

    cdef int set_last_motion_ptr(self, const double* u, const double* J_a, double* q, double dt,
                                 double sdot, double* v, double* omega) except -1:
        """set_last_motion() at pointers: J_a row-major (6, n); sets v and omega."""
        cdef Py_ssize_t n = self.n_joints, i, k
        self._need_nodes("PlanTable.set_last_motion")
        cdef double* row = self._nodes.at(self._nodes.n - 1)
        cdef double acc, ratio, ul = u[0], ur = u[1], qk
        cdef double[:, ::1] J_bu = self._J_bu
        cdef double[::1] qd_max = self._qd_max, q_min = self._q_min, q_max = self._q_max
        ratio = max(fabs(ul), fabs(ur)) / self._wheel_limit
        if ratio > 1.0:
            ul, ur = ul / ratio, ur / ratio
        row[_VEL] = J_bu[0, 0] * ul + J_bu[0, 1] * ur
        row[_VEL + 1] = J_bu[1, 0] * ul + J_bu[1, 1] * ur
        ratio = 0.0
        for k in range(n):
            acc = fabs(u[2 + k]) / qd_max[k]
            if acc > ratio:
                ratio = acc
        for k in range(n):
            acc = u[2 + k] / ratio if ratio > 1.0 else u[2 + k]
            qk = q[k] + acc * dt
            if qk < q_min[k] or qk > q_max[k]:
                qk = q_min[k] if qk < q_min[k] else q_max[k]
                acc = (qk - q[k]) / dt  # the motion the limit leaves
            q[k] = qk
            row[_U_A + k] = acc
        for i in range(6):
            acc = 0.0
            for k in range(n):
                acc += J_a[i * n + k] * row[_U_A + k]
            row[_TWIST + i] = acc
        row[_U_A + n] = sdot
        v[0], omega[0] = row[_VEL], row[_VEL + 1]
        return 0

    def project_base(self, double d_b, double theta_b, Py_ssize_t k_prev):
        """s_b = argmin_s (r_b^d(s) - r_b)^T W_b (r_b^d(s) - r_b), windowed."""
        cdef ProjC c
        self.project_base_c(d_b, theta_b, k_prev, &c)
        return Projection(c.k, c.alpha, c.s, c.dist2)

    cdef int project_base_c(self, double d_b, double theta_b, Py_ssize_t k_prev,
                            ProjC* out) except -1:
        cdef double y[2]
        self._need_nodes("PlanTable.project_base")
        y[0], y[1] = self._sqrt_wb0 * d_b, self._sqrt_wb1 * theta_b
        return self.base_line.project_c(y, k_prev, 1e-12, out)

    def project_arm(self, const double[:, :] T_arm_ee, Py_ssize_t k_prev):
        """s_a = argmin_s (r_a^d(s) - r_a)^T W_a (r_a^d(s) - r_a), windowed."""
        cdef double T[16]
        cdef ProjC c
        need_shape(T_arm_ee.shape[0], T_arm_ee.shape[1], 4, 4, "PlanTable.project_arm", "T_arm_ee")
        load_matrix(T_arm_ee, T)
        self.project_arm_c(T, k_prev, &c)
        return Projection(c.k, c.alpha, c.s, c.dist2)

    cdef int project_arm_c(self, const double* T_arm_ee, Py_ssize_t k_prev, ProjC* out) except -1:
        """project_arm() of a row-major (4, 4) pose."""
        cdef double p[3]
        cdef double R[9]
        cdef double y[12]
        cdef int i, j
        self._need_nodes("PlanTable.project_arm")
        for i in range(3):
            p[i] = T_arm_ee[4 * i + 3]
            for j in range(3):
                R[3 * i + j] = T_arm_ee[4 * i + j]
        embed_pose(p, R, self._w_pos, self._w_rot, y)
        return self.arm_line.project_c(y, k_prev, 1e-12, out)

    cpdef void release_before(self, Py_ssize_t k):
        """Nodes before k will not be asked for again (their memory may be reused)."""
        self._nodes.release_before(k)
        self.base_line.release_before(k)
        self.arm_line.release_before(k)

    cdef int _need_nodes(self, str where) except -1:
        if self._nodes.n == 0:
            raise ValueError(f"{where}: the plan has no node yet")
        return 0

    cdef Py_ssize_t interpolate(self, double s, double* out, double* alpha) except -1:
        """The plan at progress s into out (a node row); returns k, sets alpha.

        Positions and joints are interpolated along the segment, the rotation by slerp;
        the velocities are the segment's (they hold from node k on).
        """
        cdef Py_ssize_t k, n = self.n_joints, i
        cdef double a
        self._need_nodes("PlanTable.interpolate")
        k = self.base_line.locate_c(s, &a)
        # a point within rounding of the segment's end is at the next node, whose
        # feed-forward (zero at the plan's end) applies, not the segment's
        if a >= 1.0 or (
            k + 1 < self._nodes.n and self.base_line.s_at(k + 1) - s <= _S_ROUNDING_M
        ):
            k, a = k + 1, 0.0
        cdef double* node = self._nodes.at(k)
        cdef double* nxt
        cdef Py_ssize_t q0 = _U_A + n + 1
        for i in range(_VEL, q0):  # the segment's velocities
            out[i] = node[i]
        if a > 0.0:
            nxt = self._nodes.at(k + 1)
            for i in range(_R_A):  # r_b and p_a
                out[i] = node[i] + a * (nxt[i] - node[i])
            slerp(&node[_R_A], &nxt[_R_A], a, &out[_R_A])
            for i in range(q0, q0 + n):  # the joints
                out[i] = node[i] + a * (nxt[i] - node[i])
        else:
            for i in range(_VEL):
                out[i] = node[i]
            for i in range(q0, q0 + n):
                out[i] = node[i]
        alpha[0] = a
        return k

    def at(self, double s):
        """The plan at progress s: interpolated references, the segment's feed-forward."""
        cdef Py_ssize_t n = self.n_joints
        cdef double alpha
        buf = np.empty(_U_A + 2 * n + 1)
        cdef double[::1] out = buf
        cdef PlanPoint point = PlanPoint.__new__(PlanPoint)
        point.k = self.interpolate(s, &out[0], &alpha)
        point.alpha, point.sdot = alpha, out[_U_A + n]
        point.r_b, point.p_a = buf[:2], buf[_P_A:_R_A]
        point.R_a = buf[_R_A:_VEL].reshape(3, 3)
        point.rdot_b, point.twist_a = buf[_VEL:_TWIST], buf[_TWIST:_U_A]
        point.u_a = buf[_U_A : _U_A + n]
        point.q_a = buf[_U_A + n + 1 :]
        return point
