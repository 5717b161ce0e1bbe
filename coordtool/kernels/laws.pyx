# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Task-space control laws (eq. 11-12, 16), manipulability gradient, pose errors, trace rows.

The arithmetic at pointers, shared by control.pyx (the checked entry points core calls
step by step) and loop.pyx (the compiled closed loop): one code, so both give the same
figures to the last bit.
"""

from libc.math cimport cos, fmod, sin, sqrt

from coordtool.kernels.plan cimport _P_A, _R_A, _TWIST, _U_A, _VEL
from coordtool.kernels.dense cimport cholesky, cholesky_solve, psd_solve
from coordtool.kernels.so3 cimport log3, mat3_mul, mat3_mul_t, mat3_t_mul, rpy
from coordtool.kernels.checks cimport MAX_U, need_index


cdef inline void copy_rotation(const double* T, double* R) noexcept:
    """R (9) = the rotation of the row-major pose T (16)."""
    cdef int i, j
    for i in range(3):
        for j in range(3):
            R[3 * i + j] = T[4 * i + j]


cdef void world_arm(const double* base, const double* T_base_arm, double* R,
                    double* p) noexcept:
    """T_world_arm = T_world_base(base) T_base_arm as R (3x3) and p (3)."""
    cdef double c = cos(base[2]), s = sin(base[2])
    cdef int j
    for j in range(3):
        R[j] = c * T_base_arm[j] - s * T_base_arm[4 + j]
        R[3 + j] = s * T_base_arm[j] + c * T_base_arm[4 + j]
        R[6 + j] = T_base_arm[8 + j]
    p[0] = c * T_base_arm[3] - s * T_base_arm[7] + base[0]
    p[1] = s * T_base_arm[3] + c * T_base_arm[7] + base[1]
    p[2] = T_base_arm[11]


cdef void compose(const double* R, const double* p, const double* T_arm_ee, double* R_out,
                  double* p_out) noexcept:
    """(R_out, p_out) = (R, p) T_arm_ee."""
    cdef double Ra[9]
    cdef int i
    copy_rotation(T_arm_ee, Ra)
    mat3_mul(R, Ra, R_out)
    for i in range(3):
        p_out[i] = (R[3 * i] * T_arm_ee[3] + R[3 * i + 1] * T_arm_ee[7]
                    + R[3 * i + 2] * T_arm_ee[11] + p[i])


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


cdef void resolve(const double* J, int m, const double* xdot, double* u,
                  double damping) noexcept:
    """u = u + J^+ (xdot - J u) with J^+ = J^T (J J^T + damping^2 I)^+ (eq. 11).

    J is (6, m) row-major and u holds u0 on entry. A damping that is negligible against
    J J^T (zero, as in the paper's eq. 11) takes the pseudo-inverse through an
    eigen-decomposition, as numpy's lstsq would, so a singular J stays finite.
    """
    cdef double A[36]
    cdef double y[6]
    cdef double acc, diag_max = 0.0
    cdef int i, j, k
    for i in range(6):
        for j in range(i + 1):
            acc = 0.0
            for k in range(m):
                acc += J[i * m + k] * J[j * m + k]
            A[i * 6 + j] = acc
            A[j * 6 + i] = acc
        if A[i * 6 + i] > diag_max:
            diag_max = A[i * 6 + i]
        A[i * 6 + i] += damping * damping
        acc = xdot[i]
        for k in range(m):
            acc -= J[i * m + k] * u[k]
        y[i] = acc
    # the damping makes J J^T + damping^2 I definite only when it is not lost to rounding
    psd_solve(A, 6, y, damping * damping > 1e-12 * diag_max)
    for k in range(m):
        acc = 0.0
        for i in range(6):
            acc += J[i * m + k] * y[i]
        u[k] += acc


cdef void weighted_resolve(double* J, int m, const double* xdot, double* u, double damping,
                           const double* scale) noexcept:
    """resolve in the metric of W = diag(scale)^-2: u = u0 + J_W^+ (xdot - J u0).

    J_W^+ = W^-1 J^T (J W^-1 J^T + damping^2 I)^+, by resolving J S (S = diag(scale)) for
    S^-1 u and multiplying back; with every scale 1 this is resolve, bit for bit.
    J (6, m) is scaled in place; u holds u0 on entry.
    """
    cdef int i, k
    for k in range(m):
        for i in range(6):
            J[i * m + k] *= scale[k]
        u[k] /= scale[k]
    resolve(J, m, xdot, u, damping)
    for k in range(m):
        u[k] *= scale[k]


cdef inline void pose_error(const double* p_d, const double* R_d, const double* p,
                            const double* R, double gain, const double* ff,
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



cdef void task_space_ptr(double* u, double* R, double* p, const double* J_a,
                         const double* T_arm_ee, const double* base, const double* T_base_arm,
                         const double* p_d, const double* R_d, const double* twist, double k_r,
                         double k_null, double damping, double half_r, double r_over_w,
                         const double* u0_arm, const double* scale, int n) noexcept:
    """Eq. 11-12 on the whole robot: u (2+n) and the pose T_world_ee as R (9), p (3).

    u0 = k_null grad w + u0_arm on the arm, 0 on the wheels; the pseudo-inverse is
    weighted by W = diag(scale)^-2 (see weighted_resolve). J_a is (6, n) in the arm base
    frame, T_arm_ee its pose (16); p_d, R_d the desired pose; twist (6) world-aligned.
    """
    cdef int m = n + 2, i, k
    cdef double Rw[9]
    cdef double pw[3]
    cdef double J[6 * MAX_U]
    cdef double x[6]
    cdef double u0[MAX_U]
    cdef double c = cos(base[2]), s = sin(base[2]), dx, dy
    world_arm(base, T_base_arm, Rw, pw)
    compose(Rw, pw, T_arm_ee, R, p)
    dx, dy = p[0] - base[0], p[1] - base[1]
    # base columns of J_b J_b^adm J_b^u in closed form (eq. 3, 7, 9); arm columns R J_a
    for i in range(6):
        J[i * m] = 0.0
        J[i * m + 1] = 0.0
    J[0], J[1] = half_r * c + r_over_w * dy, half_r * c - r_over_w * dy
    J[m], J[m + 1] = half_r * s - r_over_w * dx, half_r * s + r_over_w * dx
    J[5 * m], J[5 * m + 1] = -r_over_w, r_over_w
    for k in range(n):
        for i in range(3):
            J[i * m + 2 + k] = (Rw[3 * i] * J_a[k] + Rw[3 * i + 1] * J_a[n + k]
                                + Rw[3 * i + 2] * J_a[2 * n + k])
            J[(3 + i) * m + 2 + k] = (Rw[3 * i] * J_a[3 * n + k] + Rw[3 * i + 1] * J_a[4 * n + k]
                                      + Rw[3 * i + 2] * J_a[5 * n + k])
    pose_error(p_d, R_d, p, R, k_r, twist, 1.0, x)
    u0[0] = u0[1] = 0.0
    if k_null > 0.0:
        manipulability_gradient(J_a, n, &u0[2])
        for k in range(n):
            u0[2 + k] = u0[2 + k] * k_null + u0_arm[k]
    else:
        for k in range(n):
            u0[2 + k] = u0_arm[k]
    weighted_resolve(J, m, x, u0, damping, scale)
    for k in range(m):
        u[k] = u0[k]


cdef double perceptive_ptr(double* u, double* R_ee, double* p_ee, double* p_ref,
                           double* R_ref, PlanTable plan, DesiredPath desired, double s_b,
                           double s_a, double s_star_prev, double dt, const double* J_a,
                           const double* T_a, const double* q, const double* base, double d_b,
                           const double* T_base_arm, const double* J_bu_inv, double k_b,
                           double k_a, double k_posture, double damping, double lead_tol_m,
                           bint world_reference, const double* u0_arm,
                           const double* scale_arm) except? -1.0:
    """Eq. 16 at s* = min(s_b, s_a): u (2+n), T_world_ee as R_ee, p_ee, the reference
    p_ref (3), R_ref (9); returns s* (control.perceptive_command tells the law)."""
    cdef Py_ssize_t n = plan.n_joints, k, i, j
    cdef double row[_U_A + 2 * MAX_U + 1]
    cdef double Rw[9]
    cdef double pw[3]
    cdef double pa_w[3]
    cdef double Ra_w[9]
    cdef double Ja[6 * MAX_U]
    cdef double Rm[9]
    cdef double pm[3]
    cdef double x[6]
    cdef double ua[MAX_U]
    cdef double* p_a = &row[_P_A]
    cdef double* R_a = &row[_R_A]
    cdef double alpha, sigma = 0.0, sdot, ff_b, ff_a, v, w, d
    cdef double s_star = s_b if s_b < s_a else s_a
    cdef double lead = s_star + lead_tol_m
    k = plan.interpolate(s_star, row, &alpha)
    # the desired path is the plan's (node k of one is node k of the other)
    need_index(k, desired._nodes.start, desired._nodes.n, "perceptive_command", "the plan's node")
    sdot = row[_U_A + n]
    if sdot > 0.0:
        sigma = min(1.0, max(0.0, (s_star - s_star_prev) / (dt * sdot)))
    ff_b = sigma if s_b > lead else 1.0
    ff_a = sigma if s_a > lead else 1.0
    desired.pose_ptr(k, alpha, p_ref, R_ref)
    world_arm(base, T_base_arm, Rw, pw)
    if world_reference:
        for i in range(3):
            d = 0.0
            for j in range(3):
                d += Rw[3 * j + i] * (p_ref[j] - pw[j])
            pa_w[i] = d
        mat3_t_mul(Rw, R_ref, Ra_w)
        p_a, R_a = pa_w, Ra_w
    v = ff_b * row[_VEL] + k_b * (row[0] - d_b)
    w = ff_b * row[_VEL + 1] + k_b * (row[1] - base[2])
    u[0] = J_bu_inv[0] * v + J_bu_inv[1] * w
    u[1] = J_bu_inv[2] * v + J_bu_inv[3] * w
    for i in range(6 * n):
        Ja[i] = J_a[i]
    copy_rotation(T_a, Rm)
    for i in range(3):
        pm[i] = T_a[4 * i + 3]
    pose_error(p_a, R_a, pm, Rm, k_a, &row[_TWIST], ff_a, x)
    for j in range(n):
        ua[j] = ff_a * row[_U_A + j] + k_posture * (row[_U_A + n + 1 + j] - q[j]) + u0_arm[j]
    weighted_resolve(Ja, n, x, ua, damping, scale_arm)
    for j in range(n):
        u[2 + j] = ua[j]
    compose(Rw, pw, T_a, R_ee, p_ee)
    return s_star


cdef void record_row_ptr(double* row, double t_s, const double* R, const double* p,
                         const double* p_ref, const double* R_ref, double e_contour,
                         double lag, double s_d, double s_star, double s_a,
                         double s_b) noexcept:
    """The trace row (22) of the pose (R, p) against the reference (p_ref, R_ref)
    (control.record_row tells the fields)."""
    cdef double pi = 3.14159265358979323846
    cdef double E[9]
    cdef double w[3]
    cdef double d, e2 = 0.0
    cdef int i
    row[0] = t_s
    for i in range(3):
        row[1 + i] = p[i]
        row[7 + i] = p_ref[i]
        d = p_ref[i] - p[i]
        e2 += d * d
    rpy(R, &row[4])
    rpy(R_ref, &row[10])
    row[13] = sqrt(e2)
    d = fmod(row[12] - row[6] + pi, 2.0 * pi)  # Python's %: the result takes the divisor's sign
    if d < 0.0:
        d += 2.0 * pi
    row[14] = d - pi
    mat3_mul_t(R_ref, R, E)
    row[15] = log3(E, w)
    row[16], row[17], row[18] = e_contour, lag, s_d
    row[19], row[20], row[21] = s_star, s_a, s_b
