# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Task-space control laws (eq. 11-12, 16), manipulability gradient and pose errors."""

from libc.math cimport cos, fmod, sin, sqrt

from coordtool.kernels.so3 cimport (
    cholesky, cholesky_solve, exp3, log3, mat3_mul, mat3_mul_t, rpy, slerp,
)

cdef enum:
    MAX_U = 34  # two wheels and up to 32 arm joints

MAX_JOINTS = MAX_U - 2


cdef inline void copy_rotation(const double[:, :] T, double* R) noexcept:
    cdef int i, j
    for i in range(3):
        for j in range(3):
            R[3 * i + j] = T[i, j]


cdef void world_arm(const double[::1] base, const double[:, ::1] T_base_arm, double* R,
                    double* p) noexcept:
    """T_world_arm = T_world_base(base) T_base_arm as R (3x3) and p (3)."""
    cdef double c = cos(base[2]), s = sin(base[2])
    cdef int j
    for j in range(3):
        R[j] = c * T_base_arm[0, j] - s * T_base_arm[1, j]
        R[3 + j] = s * T_base_arm[0, j] + c * T_base_arm[1, j]
        R[6 + j] = T_base_arm[2, j]
    p[0] = c * T_base_arm[0, 3] - s * T_base_arm[1, 3] + base[0]
    p[1] = s * T_base_arm[0, 3] + c * T_base_arm[1, 3] + base[1]
    p[2] = T_base_arm[2, 3]


cdef void compose(const double* R, const double* p, const double[:, :] T_arm_ee,
                  double* R_out, double* p_out) noexcept:
    """(R_out, p_out) = (R, p) T_arm_ee."""
    cdef double Ra[9]
    cdef int i
    copy_rotation(T_arm_ee, Ra)
    mat3_mul(R, Ra, R_out)
    for i in range(3):
        p_out[i] = (R[3 * i] * T_arm_ee[0, 3] + R[3 * i + 1] * T_arm_ee[1, 3]
                    + R[3 * i + 2] * T_arm_ee[2, 3] + p[i])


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
    """T_world_ee = T_world_base(base) T_base_arm T_arm_ee, written into T_out (4, 4)."""
    cdef double R[9]
    cdef double p[3]
    cdef double Re[9]
    cdef double pe[3]
    world_arm(base, T_base_arm, R, p)
    compose(R, p, T_arm_ee, Re, pe)
    store_pose(Re, pe, T_out)


cdef double manipulability_gradient(const double* Ja, int n, double* grad) noexcept:
    """w = sqrt(det(J J^T)) and grad (n) = dw/dq for the (6, n) row-major Ja.

    With G = (J J^T)^-1 J: dw/dq_k = w (z_k . sum_{i>k} C_i + Jv_k . sum_{i<=k} D_i),
    C_i = Jv_i x Gv_i + Jw_i x Gw_i, D_i = Gv_i x Jw_i (see kinematics). At a
    singularity w and grad are 0.
    """
    cdef double A[36]
    cdef double G[6 * MAX_U]
    cdef double C[3 * MAX_U]
    cdef double D[3 * MAX_U]
    cdef double col[6]
    cdef double w = 1.0, acc0, acc1, acc2
    cdef int i, j, k
    for i in range(6):
        for j in range(6):
            acc0 = 0.0
            for k in range(n):
                acc0 += Ja[i * n + k] * Ja[j * n + k]
            A[i * 6 + j] = acc0
    if not cholesky(A, 6):
        for k in range(n):
            grad[k] = 0.0
        return 0.0
    for i in range(6):
        w *= A[i * 6 + i]  # sqrt(det) = product of the factor's diagonal
    for k in range(n):
        for i in range(6):
            col[i] = Ja[i * n + k]
        cholesky_solve(A, 6, col)
        for i in range(6):
            G[i * n + k] = col[i]
    for k in range(n):
        # Jv = rows 0-2, Jw = rows 3-5 (the same split for G)
        C[3 * k] = (Ja[n + k] * G[2 * n + k] - Ja[2 * n + k] * G[n + k]
                    + Ja[4 * n + k] * G[5 * n + k] - Ja[5 * n + k] * G[4 * n + k])
        C[3 * k + 1] = (Ja[2 * n + k] * G[k] - Ja[k] * G[2 * n + k]
                        + Ja[5 * n + k] * G[3 * n + k] - Ja[3 * n + k] * G[5 * n + k])
        C[3 * k + 2] = (Ja[k] * G[n + k] - Ja[n + k] * G[k]
                        + Ja[3 * n + k] * G[4 * n + k] - Ja[4 * n + k] * G[3 * n + k])
        D[3 * k] = G[n + k] * Ja[5 * n + k] - G[2 * n + k] * Ja[4 * n + k]
        D[3 * k + 1] = G[2 * n + k] * Ja[3 * n + k] - G[k] * Ja[5 * n + k]
        D[3 * k + 2] = G[k] * Ja[4 * n + k] - G[n + k] * Ja[3 * n + k]
    acc0 = acc1 = acc2 = 0.0  # suffix sum of C over i > k
    for k in range(n - 1, -1, -1):
        grad[k] = Ja[3 * n + k] * acc0 + Ja[4 * n + k] * acc1 + Ja[5 * n + k] * acc2
        acc0 += C[3 * k]
        acc1 += C[3 * k + 1]
        acc2 += C[3 * k + 2]
    acc0 = acc1 = acc2 = 0.0  # prefix sum of D over i <= k
    for k in range(n):
        acc0 += D[3 * k]
        acc1 += D[3 * k + 1]
        acc2 += D[3 * k + 2]
        grad[k] = w * (grad[k] + Ja[k] * acc0 + Ja[n + k] * acc1 + Ja[2 * n + k] * acc2)
    return w


cdef bint resolve(const double* J, int m, const double* xdot, double* u,
                  double damping) noexcept:
    """u = u + J^+ (xdot - J u) with J^+ = J^T (J J^T + damping^2 I)^-1 (eq. 11).

    J is (6, m) row-major and u holds u0 on entry. False if J J^T + damping^2 I is not
    positive definite (an undamped singular J); u is then unchanged.
    """
    cdef double A[36]
    cdef double y[6]
    cdef double acc
    cdef int i, j, k
    for i in range(6):
        for j in range(i + 1):
            acc = 0.0
            for k in range(m):
                acc += J[i * m + k] * J[j * m + k]
            A[i * 6 + j] = acc
            A[j * 6 + i] = acc
        A[i * 6 + i] += damping * damping
        acc = xdot[i]
        for k in range(m):
            acc -= J[i * m + k] * u[k]
        y[i] = acc
    if not cholesky(A, 6):
        return False
    cholesky_solve(A, 6, y)
    for k in range(m):
        acc = 0.0
        for i in range(6):
            acc += J[i * m + k] * y[i]
        u[k] += acc
    return True


cdef inline void pose_error(const double* p_d, const double* R_d, const double* p,
                            const double* R, double gain, const double[::1] ff,
                            double ff_scale, double* xdot) noexcept:
    """xdot = ff_scale ff + gain [p_d - p; log(R_d R^T)] (world-aligned, eq. 12)."""
    cdef double E[9]
    cdef double w[3]
    cdef int i
    mat3_mul_t(R_d, R, E)
    log3(E, w)
    for i in range(3):
        xdot[i] = ff_scale * ff[i] + gain * (p_d[i] - p[i])
        xdot[3 + i] = ff_scale * ff[3 + i] + gain * w[i]


def task_space_command(double[::1] u, double[:, ::1] T_out, const double[:, :] J_a,
                       const double[:, :] T_arm_ee, const double[::1] base,
                       const double[:, ::1] T_base_arm, const double[::1] p_d,
                       const double[:, ::1] R_d, const double[::1] twist, double k_r,
                       double k_null, double damping, double half_r, double r_over_w):
    """Eq. 11-12 on the whole robot: u (2+n) and T_out (4, 4) = T_world_ee are written.

    Args:
        J_a: (6, n) arm Jacobian in the arm base frame; T_arm_ee: (4, 4) its pose.
        base: (3,) base pose; T_base_arm: (4, 4) the arm's mounting.
        p_d, R_d: desired pose (world); twist: (6,) desired twist, world-aligned.
        half_r, r_over_w: wheel radius / 2 and wheel radius / track width.

    Returns:
        False if the damped system was singular (u is then not written).
    """
    cdef int n = J_a.shape[1], m = n + 2, i, k
    cdef double Rw[9]
    cdef double pw[3]
    cdef double R[9]
    cdef double p[3]
    cdef double Rd[9]
    cdef double J[6 * MAX_U]
    cdef double Ja[6 * MAX_U]
    cdef double x[6]
    cdef double u0[MAX_U]
    cdef double c = cos(base[2]), s = sin(base[2]), dx, dy
    world_arm(base, T_base_arm, Rw, pw)
    compose(Rw, pw, T_arm_ee, R, p)
    store_pose(R, p, T_out)
    dx, dy = p[0] - base[0], p[1] - base[1]
    for i in range(6):
        for k in range(n):
            Ja[i * n + k] = J_a[i, k]
    # base columns of J_b J_b^adm J_b^u in closed form (eq. 3, 7, 9); arm columns R J_a
    for i in range(6):
        J[i * m] = 0.0
        J[i * m + 1] = 0.0
    J[0], J[1] = half_r * c + r_over_w * dy, half_r * c - r_over_w * dy
    J[m], J[m + 1] = half_r * s - r_over_w * dx, half_r * s + r_over_w * dx
    J[5 * m], J[5 * m + 1] = -r_over_w, r_over_w
    for k in range(n):
        for i in range(3):
            J[i * m + 2 + k] = (Rw[3 * i] * Ja[k] + Rw[3 * i + 1] * Ja[n + k]
                                + Rw[3 * i + 2] * Ja[2 * n + k])
            J[(3 + i) * m + 2 + k] = (Rw[3 * i] * Ja[3 * n + k] + Rw[3 * i + 1] * Ja[4 * n + k]
                                      + Rw[3 * i + 2] * Ja[5 * n + k])
    for i in range(3):
        Rd[3 * i], Rd[3 * i + 1], Rd[3 * i + 2] = R_d[i, 0], R_d[i, 1], R_d[i, 2]
    pose_error(&p_d[0], Rd, p, R, k_r, twist, 1.0, x)
    u0[0] = u0[1] = 0.0
    if k_null > 0.0:
        manipulability_gradient(Ja, n, &u0[2])
        for k in range(n):
            u0[2 + k] *= k_null
    else:
        for k in range(n):
            u0[2 + k] = 0.0
    if not resolve(J, m, x, u0, damping):
        return False
    for k in range(m):
        u[k] = u0[k]
    return True


def arm_command(double[::1] u_a, const double[:, :] J_a, const double[:, :] T_arm_ee,
                const double[::1] p_a, const double[:, ::1] R_a, const double[::1] twist_a,
                const double[::1] u0, double ff, double k_a, double damping):
    """The arm's half of eq. 16 in its base frame: u_a (n) is written.

    u_a = J_a^+ (ff twist_a + k_a (r_a^d - r_a)) + (I - J_a^+ J_a) ff u0.

    Returns:
        False if the damped system was singular (u_a is then not written).
    """
    cdef int n = J_a.shape[1], i, k
    cdef double Ja[6 * MAX_U]
    cdef double R[9]
    cdef double Rd[9]
    cdef double p[3]
    cdef double x[6]
    cdef double u[MAX_U]
    for i in range(6):
        for k in range(n):
            Ja[i * n + k] = J_a[i, k]
    copy_rotation(T_arm_ee, R)
    for i in range(3):
        p[i] = T_arm_ee[i, 3]
        Rd[3 * i], Rd[3 * i + 1], Rd[3 * i + 2] = R_a[i, 0], R_a[i, 1], R_a[i, 2]
    pose_error(&p_a[0], Rd, p, R, k_a, twist_a, ff, x)
    for k in range(n):
        u[k] = ff * u0[k]
    if not resolve(Ja, n, x, u, damping):
        return False
    for k in range(n):
        u_a[k] = u[k]
    return True


def manipulability_gradient_of(const double[:, :] J_a, double[::1] grad):
    """grad (n) = dw/dq of w = sqrt(det(J_a J_a^T)); returns w (both 0 at a singularity)."""
    cdef int n = J_a.shape[1], i, k
    cdef double Ja[6 * MAX_U]
    for i in range(6):
        for k in range(n):
            Ja[i * n + k] = J_a[i, k]
    return manipulability_gradient(Ja, n, &grad[0])


def rotate_world(double[:, ::1] R, const double[::1] omega, double dt):
    """R = exp(omega dt) R in place: a world-frame angular velocity (3,) held over dt."""
    cdef double w[3]
    cdef double E[9]
    cdef double R0[9]
    cdef double out[9]
    cdef int i, j
    for i in range(3):
        w[i] = omega[i] * dt
        for j in range(3):
            R0[3 * i + j] = R[i, j]
    exp3(w, E)
    mat3_mul(E, R0, out)
    for i in range(3):
        for j in range(3):
            R[i, j] = out[3 * i + j]


def interpolate_rotation(double[:, ::1] R, const double[::1] R0, const double[::1] R1,
                         double alpha):
    """R (3, 3) = R0 exp(alpha log(R0^T R1)) for rotations stored as rows of 9."""
    cdef double out[9]
    cdef int i, j
    slerp(&R0[0], &R1[0], alpha, out)
    for i in range(3):
        for j in range(3):
            R[i, j] = out[3 * i + j]


def record_pose(double[::1] row, const double[:, ::1] T, const double[::1] p_ref,
                const double[:, ::1] R_ref):
    """Fill row[1:16]: pose (6), reference pose (6), e_pos, e_yaw (wrapped), e_rot.

    Poses are x y z roll pitch yaw with the angles of Pinocchio's matrixToRpy.
    """
    cdef double pi = 3.14159265358979323846
    cdef double R[9]
    cdef double Rr[9]
    cdef double E[9]
    cdef double w[3]
    cdef double d, e2 = 0.0
    cdef int i, j
    for i in range(3):
        row[1 + i] = T[i, 3]
        row[7 + i] = p_ref[i]
        d = p_ref[i] - T[i, 3]
        e2 += d * d
        for j in range(3):
            R[3 * i + j] = T[i, j]
            Rr[3 * i + j] = R_ref[i, j]
    rpy(R, &row[4])
    rpy(Rr, &row[10])
    row[13] = sqrt(e2)
    d = fmod(row[12] - row[6] + pi, 2.0 * pi)  # Python's %: the result takes the divisor's sign
    if d < 0.0:
        d += 2.0 * pi
    row[14] = d - pi
    mat3_mul_t(Rr, R, E)
    row[15] = log3(E, w)
