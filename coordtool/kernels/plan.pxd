# cython: language_level=3

from coordtool.kernels.polyline cimport Polyline, ProjC
from coordtool.kernels.rows cimport RowTable

cdef enum:
    _P_A = 2  # node row: r_b (2) | p_a (3) | R_a (9) || rdot_b (2) | twist_a (6) | u_a (n) | sdot
    _R_A = 5
    _VEL = 14
    _TWIST = 16
    _U_A = 22  # then sdot at _U_A + n, and the joints q (n) from _U_A + n + 1


cdef class PlanPoint:
    cdef readonly Py_ssize_t k
    cdef readonly double alpha, sdot
    cdef readonly object r_b, rdot_b, p_a, R_a, twist_a, u_a, q_a


cdef class PlanTable:
    cdef readonly Py_ssize_t n_joints
    cdef RowTable _nodes
    cdef readonly Polyline base_line, arm_line
    cdef double _sqrt_wb0, _sqrt_wb1, _w_pos, _w_rot, _wheel_limit
    cdef double[:, ::1] _J_bu
    cdef double[::1] _qd_max, _q_min, _q_max

    cdef int _need_nodes(self, str where) except -1
    cdef int append_node_ptr(self, double s, double d_b, double theta_b, const double* T_arm_ee,
                             const double* q) except -1
    cdef int set_last_motion_ptr(self, const double* u, const double* J_a, double* q, double dt,
                                 double sdot, double* v, double* omega) except -1
    cdef int project_base_c(self, double d_b, double theta_b, Py_ssize_t k_prev,
                            ProjC* out) except -1
    cdef int project_arm_c(self, const double* T_arm_ee, Py_ssize_t k_prev, ProjC* out) except -1
    cdef Py_ssize_t interpolate(self, double s, double* out, double* alpha) except -1
    cpdef void release_before(self, Py_ssize_t k)
