# cython: language_level=3
# Inline 3x3 rotations shared by the kernels (row-major C arrays), and a matrix copied into one.

from libc.math cimport atan2, cos, hypot, sin, sqrt


cdef inline void mat3_mul(const double* A, const double* B, double* C) noexcept nogil:
    """C = A B."""
    cdef int i, j
    for i in range(3):
        for j in range(3):
            C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j]


cdef inline void mat3_mul_t(const double* A, const double* B, double* C) noexcept nogil:
    """C = A B^T."""
    cdef int i, j
    for i in range(3):
        for j in range(3):
            C[3 * i + j] = (
                A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2]
            )


cdef inline void mat3_t_mul(const double* A, const double* B, double* C) noexcept nogil:
    """C = A^T B."""
    cdef int i, j
    for i in range(3):
        for j in range(3):
            C[3 * i + j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j]


cdef inline double log3(const double* R, double* w) noexcept nogil:
    """Rotation vector w (3) of a rotation R; returns its angle in [0, pi].

    The angle comes from atan2(sin, cos), accurate at every angle; near pi the axis is
    read from the symmetric part, where the antisymmetric one vanishes.
    """
    cdef double ax = R[7] - R[5], ay = R[2] - R[6], az = R[3] - R[1]
    cdef double c = 0.5 * (R[0] + R[4] + R[8] - 1.0)
    cdef double s2 = sqrt(ax * ax + ay * ay + az * az)  # 2 sin(theta)
    cdef double theta = atan2(0.5 * s2, c)
    cdef double f, t2, d, n
    cdef int i, k
    if theta < 1e-4:
        t2 = theta * theta  # theta / (2 sin theta) by its series
        f = 0.5 * (1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0)
    elif theta < 3.14159265358979323846 - 1e-3:
        f = theta / s2
    else:
        # axis from R + R^T = 2 (c I + (1 - c) a a^T): the largest diagonal is safest
        k = 0
        for i in range(1, 3):
            if R[4 * i] > R[4 * k]:
                k = i
        d = sqrt(max((R[4 * k] - c) / (1.0 - c), 0.0))
        w[k] = d
        for i in range(3):
            if i != k:
                w[i] = 0.5 * (R[3 * i + k] + R[3 * k + i]) / ((1.0 - c) * d)
        # the sign of the axis is the antisymmetric part's (sin theta > 0)
        if w[0] * ax + w[1] * ay + w[2] * az < 0.0:
            d = -theta
        else:
            d = theta
        n = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        for i in range(3):
            w[i] *= d / n
        return theta
    w[0], w[1], w[2] = f * ax, f * ay, f * az
    return theta


cdef inline void exp3(const double* w, double* R) noexcept nogil:
    """R = exp([w]x) by Rodrigues' formula (series for tiny angles)."""
    cdef double t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    cdef double theta, a, b
    if t2 < 1e-8:
        a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
    else:
        theta = sqrt(t2)
        a = sin(theta) / theta
        b = (1.0 - cos(theta)) / t2
    R[0] = 1.0 - b * (w[1] * w[1] + w[2] * w[2])
    R[4] = 1.0 - b * (w[0] * w[0] + w[2] * w[2])
    R[8] = 1.0 - b * (w[0] * w[0] + w[1] * w[1])
    R[1] = -a * w[2] + b * w[0] * w[1]
    R[3] = a * w[2] + b * w[0] * w[1]
    R[2] = a * w[1] + b * w[0] * w[2]
    R[6] = -a * w[1] + b * w[0] * w[2]
    R[5] = -a * w[0] + b * w[1] * w[2]
    R[7] = a * w[0] + b * w[1] * w[2]


cdef inline void rpy(const double* R, double* out) noexcept nogil:
    """Roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll), as Pinocchio's matrixToRpy.

    Eigen's eulerAngles(2, 1, 0) (first angle in [0, pi]) then Pinocchio's mapping of the
    pitch into [-pi/2, pi/2]: the same branch at roll = +-pi as Pinocchio, so recorded
    angles do not jump by 2 pi where the two conventions would disagree.
    """
    cdef double pi = 3.14159265358979323846
    cdef double y = atan2(R[3], R[0])
    cdef double c2 = hypot(R[8], R[7])
    cdef double p, r, s1, c1
    if y < 0.0:
        y += pi
        p = atan2(-R[6], -c2)
    else:
        p = atan2(-R[6], c2)
    s1, c1 = sin(y), cos(y)
    r = atan2(s1 * R[2] - c1 * R[5], c1 * R[4] - s1 * R[1])
    if p < -0.5 * pi:
        p += 2.0 * pi
    if p > 0.5 * pi:
        p = pi - p
        r = r + pi if r < 0.0 else r - pi
        y -= pi
    out[0], out[1], out[2] = r, p, y


cdef inline void slerp(const double* R0, const double* R1, double alpha, double* R) noexcept nogil:
    """R = R0 exp(alpha log(R0^T R1)): the rotation a fraction alpha from R0 to R1."""
    cdef double D[9]
    cdef double w[3]
    cdef double E[9]
    mat3_t_mul(R0, R1, D)
    log3(D, w)
    w[0] *= alpha
    w[1] *= alpha
    w[2] *= alpha
    exp3(w, E)
    mat3_mul(R0, E, R)


cdef inline void load_matrix(const double[:, :] A, double* out) noexcept:
    """out (rows * cols) = A (rows, cols), row-major (the caller checks A's shape and out's
    size): e.g. a (4, 4) pose into 16 doubles."""
    cdef Py_ssize_t i, j, c = A.shape[1]
    for i in range(A.shape[0]):
        for j in range(c):
            out[i * c + j] = A[i, j]
