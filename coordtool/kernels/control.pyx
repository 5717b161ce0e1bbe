# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Task-space control laws (eq. 11-12, 16), manipulability gradient and pose errors.

The checked entry points that core calls step by step: each checks its arrays' extents,
copies them into row-major buffers and runs the law of laws.pyx (the compiled loop,
loop.pyx, runs the same functions).
"""

from coordtool.kernels.path cimport DesiredPath
from coordtool.kernels.plan cimport PlanTable
from coordtool.kernels.laws cimport (
    compose, manipulability_gradient, perceptive_ptr, record_row_ptr, resolve, task_space_ptr,
    world_arm,
)
from coordtool.kernels.checks cimport MAX_U, need_columns, need_shape, need_size
from coordtool.kernels.so3 cimport load_matrix

MAX_JOINTS = MAX_U - 2
TRACE_ROW = 22  # the floats of record_row


cdef inline void store_pose(const double* R, const double* p, double[:, ::1] T) noexcept:
    cdef int i, j
    for i in range(3):
        for j in range(3):
            T[i, j] = R[3 * i + j]
        T[i, 3] = p[i]
        T[3, i] = 0.0
    T[3, 3] = 1.0

def world_ee(double[:, ::1] T_out, const double[::1] base, const double[:, ::1] T_base_arm,
             const double[:, :] T_arm_ee):
    """T_world_ee = T_world_base(base) T_base_arm T_arm_ee, written into T_out (4, 4).

    base: (3,); T_base_arm, T_arm_ee: (4, 4).
    """
    cdef double R[9]
    cdef double p[3]
    cdef double Re[9]
    cdef double pe[3]
    cdef double Tb[16]
    cdef double Ta[16]
    need_shape(T_out.shape[0], T_out.shape[1], 4, 4, "world_ee", "T_out")
    need_size(base.shape[0], 3, "world_ee", "base")
    need_shape(T_base_arm.shape[0], T_base_arm.shape[1], 4, 4, "world_ee", "T_base_arm")
    need_shape(T_arm_ee.shape[0], T_arm_ee.shape[1], 4, 4, "world_ee", "T_arm_ee")
    load_matrix(T_base_arm, Tb)
    load_matrix(T_arm_ee, Ta)
    world_arm(&base[0], Tb, R, p)
    compose(R, p, Ta, Re, pe)
    store_pose(Re, pe, T_out)


def resolve_task(double[::1] u, const double[:, :] J, const double[::1] xdot,
                 const double[::1] u0, double damping):
    """u (m) = u0 + J^+ (xdot - J u0) for a (6, m) J: eq. 11's redundancy resolution."""
    need_columns(J.shape[0], J.shape[1], 6, MAX_U, "resolve_task", "J")
    cdef int m = J.shape[1], i, k
    cdef double Jc[6 * MAX_U]
    cdef double x[6]
    cdef double v[MAX_U]
    need_size(u.shape[0], m, "resolve_task", "u")
    need_size(xdot.shape[0], 6, "resolve_task", "xdot")
    need_size(u0.shape[0], m, "resolve_task", "u0")
    for i in range(6):
        x[i] = xdot[i]
        for k in range(m):
            Jc[i * m + k] = J[i, k]
    for k in range(m):
        v[k] = u0[k]
    resolve(Jc, m, x, v, damping)
    for k in range(m):
        u[k] = v[k]


def task_space_command(double[::1] u, double[:, ::1] T_out, const double[:, :] J_a,
                       const double[:, :] T_arm_ee, const double[::1] base,
                       const double[:, ::1] T_base_arm, const double[::1] p_d,
                       const double[:, ::1] R_d, const double[::1] twist, double k_r,
                       double k_null, double damping, double half_r, double r_over_w,
                       const double[::1] u0_arm, const double[::1] scale):
    """Eq. 11-12 on the whole robot: u (2+n) and T_out (4, 4) = T_world_ee are written.

    u0 = k_null grad w + u0_arm on the arm, 0 on the wheels; the pseudo-inverse is
    weighted by W = diag(scale)^-2 (see weighted_resolve).

    Args:
        J_a: (6, n) arm Jacobian in the arm base frame; T_arm_ee: (4, 4) its pose.
        base: (3,) base pose; T_base_arm: (4, 4) the arm's mounting.
        p_d, R_d: desired pose (world); twist: (6,) desired twist, world-aligned.
        half_r, r_over_w: wheel radius / 2 and wheel radius / track width.
        u0_arm: (n,) further null-space motion of the joints (the limit avoidance).
        scale: (2+n,) W^-1/2 of the weighted pseudo-inverse.
    """
    need_columns(J_a.shape[0], J_a.shape[1], 6, MAX_U - 2, "task_space_command", "J_a")
    cdef int n = J_a.shape[1], m = n + 2
    cdef double R[9]
    cdef double p[3]
    cdef double Rd[9]
    cdef double Ja[6 * MAX_U]
    cdef double Ta[16]
    cdef double Tb[16]
    need_size(u.shape[0], m, "task_space_command", "u")
    need_shape(T_out.shape[0], T_out.shape[1], 4, 4, "task_space_command", "T_out")
    need_shape(T_arm_ee.shape[0], T_arm_ee.shape[1], 4, 4, "task_space_command", "T_arm_ee")
    need_size(base.shape[0], 3, "task_space_command", "base")
    need_shape(T_base_arm.shape[0], T_base_arm.shape[1], 4, 4, "task_space_command",
               "T_base_arm")
    need_size(p_d.shape[0], 3, "task_space_command", "p_d")
    need_shape(R_d.shape[0], R_d.shape[1], 3, 3, "task_space_command", "R_d")
    need_size(twist.shape[0], 6, "task_space_command", "twist")
    need_size(u0_arm.shape[0], n, "task_space_command", "u0_arm")
    need_size(scale.shape[0], m, "task_space_command", "scale")
    load_matrix(J_a, Ja)
    load_matrix(T_arm_ee, Ta)
    load_matrix(T_base_arm, Tb)
    load_matrix(R_d, Rd)
    task_space_ptr(&u[0], R, p, Ja, Ta, &base[0], Tb, &p_d[0], Rd, &twist[0], k_r, k_null,
                   damping, half_r, r_over_w, &u0_arm[0], &scale[0], n)
    store_pose(R, p, T_out)


def manipulability_gradient_of(const double[:, :] J_a, double[::1] grad):
    """grad (n) = dw/dq of w = sqrt(det(J_a J_a^T)); returns w (both 0 at a singularity)."""
    need_columns(J_a.shape[0], J_a.shape[1], 6, MAX_U, "manipulability_gradient_of", "J_a")
    cdef int n = J_a.shape[1]
    cdef double Ja[6 * MAX_U]
    need_size(grad.shape[0], n, "manipulability_gradient_of", "grad")
    load_matrix(J_a, Ja)
    return manipulability_gradient(Ja, n, &grad[0])


def perceptive_command(double[::1] u, double[:, ::1] T_world_ee, double[::1] p_ref,
                       double[:, ::1] R_ref, PlanTable plan, DesiredPath desired, double s_b,
                       double s_a, double s_star_prev, double dt, const double[:, :] J_a,
                       const double[:, :] T_a, const double[::1] q, const double[::1] base,
                       double d_b, const double[:, ::1] T_base_arm,
                       const double[:, ::1] J_bu_inv, double k_b, double k_a,
                       double k_posture, double damping, double lead_tol_m,
                       bint world_reference, const double[::1] u0_arm,
                       const double[::1] scale_arm):
    """Eq. 16 at s* = min(s_b, s_a): u (2+n), T_world_ee (4, 4), p_ref (3), R_ref (3, 3).

    u_b = (J_b^u)^-1 (ff_b rdot_b^d(s*) + k_b (r_b^d(s*) - r_b))
    u_a = J_a^+ (ff_a rdot_a^d(s*) + k_a (r_a^d(s*) - r_a))
          + (I - J_a^+ J_a) (ff_a u_a^d(s*) + k_posture (q^d(s*) - q) + u0_arm)

    with J_a^+ weighted by W = diag(scale_arm)^-2 (see weighted_resolve).

    The subsystem ahead of s* (by more than lead_tol_m) has its feed-forward ff scaled by
    sigma = (ds*/dt) / (ds/dt of the plan) in [0, 1]; the one that sets s* keeps 1.
    With world_reference the arm's reference is the desired pose at s* seen from the
    measured arm base, instead of the plan's arm pose.

    Args:
        s_b, s_a: the projections of the measured base and arm (eq. 15).
        s_star_prev: s* of the previous step; dt: control period.
        J_a, T_a: the measured arm's Jacobian (6, n) and pose (4, 4) in its base frame.
        q: (n,) the measured joints.
        base: (3,) measured base pose; d_b: its travelled distance.
        J_bu_inv: (2, 2) [v, omega] -> wheel speeds.
    """
    cdef Py_ssize_t n = plan.n_joints
    cdef double Re[9]
    cdef double pe[3]
    cdef double Pr[3]
    cdef double Rr[9]
    cdef double Ja[6 * MAX_U]
    cdef double Ta[16]
    cdef double Tb[16]
    cdef double Jb[4]
    cdef double s_star
    cdef int i, j
    cdef str where = "perceptive_command"
    need_size(u.shape[0], n + 2, where, "u")
    need_shape(T_world_ee.shape[0], T_world_ee.shape[1], 4, 4, where, "T_world_ee")
    need_size(p_ref.shape[0], 3, where, "p_ref")
    need_shape(R_ref.shape[0], R_ref.shape[1], 3, 3, where, "R_ref")
    need_shape(J_a.shape[0], J_a.shape[1], 6, n, where, "J_a")
    need_shape(T_a.shape[0], T_a.shape[1], 4, 4, where, "T_a")
    need_size(q.shape[0], n, where, "q")
    need_size(base.shape[0], 3, where, "base")
    need_shape(T_base_arm.shape[0], T_base_arm.shape[1], 4, 4, where, "T_base_arm")
    need_shape(J_bu_inv.shape[0], J_bu_inv.shape[1], 2, 2, where, "J_bu_inv")
    need_size(u0_arm.shape[0], n, where, "u0_arm")
    need_size(scale_arm.shape[0], n, where, "scale_arm")
    load_matrix(J_a, Ja)
    load_matrix(T_a, Ta)
    load_matrix(T_base_arm, Tb)
    load_matrix(J_bu_inv, Jb)
    s_star = perceptive_ptr(&u[0], Re, pe, Pr, Rr, plan, desired, s_b, s_a, s_star_prev, dt,
                            Ja, Ta, &q[0], &base[0], d_b, Tb, Jb, k_b, k_a, k_posture, damping,
                            lead_tol_m, world_reference, &u0_arm[0], &scale_arm[0])
    for i in range(3):
        p_ref[i] = Pr[i]
        for j in range(3):
            R_ref[i, j] = Rr[3 * i + j]
    store_pose(Re, pe, T_world_ee)
    return s_star


def record_row(double[::1] row, double t_s, const double[:, ::1] T, const double[::1] p_ref,
               const double[:, ::1] R_ref, double e_contour, double lag, double s_d,
               double s_star, double s_a, double s_b):
    """Fill the trace row (22): t, pose (6), reference pose (6), e_pos, e_yaw, e_rot,
    e_contour, lag, s_d, s_star, s_a, s_b.

    Poses are x y z roll pitch yaw with the angles of Pinocchio's matrixToRpy; e_yaw is
    wrapped to [-pi, pi) and e_rot is |log(R_ref R^T)|.
    """
    cdef double R[9]
    cdef double p[3]
    cdef double Pr[3]
    cdef double Rr[9]
    cdef int i, j
    need_size(row.shape[0], TRACE_ROW, "record_row", "row")
    need_shape(T.shape[0], T.shape[1], 4, 4, "record_row", "T")
    need_size(p_ref.shape[0], 3, "record_row", "p_ref")
    need_shape(R_ref.shape[0], R_ref.shape[1], 3, 3, "record_row", "R_ref")
    for i in range(3):
        p[i] = T[i, 3]
        Pr[i] = p_ref[i]
        for j in range(3):
            R[3 * i + j] = T[i, j]
            Rr[3 * i + j] = R_ref[i, j]
    record_row_ptr(&row[0], t_s, R, p, Pr, Rr, e_contour, lag, s_d, s_star, s_a, s_b)
