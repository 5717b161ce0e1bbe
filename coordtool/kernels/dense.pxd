# cython: language_level=3
# Inline solves of small symmetric systems (6x6 and below) shared by the kernels (row-major).

from libc.math cimport sqrt


cdef inline bint cholesky(double* A, int m) noexcept nogil:
    """In-place lower Cholesky factor of the SPD m x m A (row-major); False if not SPD."""
    cdef int i, j, k
    cdef double acc, s
    for j in range(m):
        acc = A[j * m + j]
        for k in range(j):
            acc -= A[j * m + k] * A[j * m + k]
        if not acc > 0.0:
            return False
        acc = sqrt(acc)
        A[j * m + j] = acc
        for i in range(j + 1, m):
            s = A[i * m + j]
            for k in range(j):
                s -= A[i * m + k] * A[j * m + k]
            A[i * m + j] = s / acc
    return True


cdef inline void cholesky_solve(const double* L, int m, double* b) noexcept nogil:
    """b = (L L^T)^-1 b in place, for the factor of cholesky()."""
    cdef int i, k
    cdef double acc
    for i in range(m):
        acc = b[i]
        for k in range(i):
            acc -= L[i * m + k] * b[k]
        b[i] = acc / L[i * m + i]
    for i in range(m - 1, -1, -1):
        acc = b[i]
        for k in range(i + 1, m):
            acc -= L[k * m + i] * b[k]
        b[i] = acc / L[i * m + i]


cdef inline void jacobi_eig(double* A, int m, double* V) noexcept nogil:
    """Eigen-decomposition of the symmetric m x m A by cyclic Jacobi rotations, in place.

    On return the diagonal of A holds the eigenvalues and the columns of V (m x m,
    row-major) the eigenvectors.
    """
    cdef int i, j, k, p, q, sweep
    cdef double off, app, aqq, apq, theta, t, c, s, akp, akq, vkp, vkq
    for i in range(m):
        for j in range(m):
            V[i * m + j] = 1.0 if i == j else 0.0
    for sweep in range(50):
        off = 0.0
        for p in range(m):
            for q in range(p + 1, m):
                off += A[p * m + q] * A[p * m + q]
        if off < 1e-300:
            return
        for p in range(m):
            for q in range(p + 1, m):
                apq = A[p * m + q]
                if apq == 0.0:
                    continue
                app, aqq = A[p * m + p], A[q * m + q]
                theta = 0.5 * (aqq - app) / apq
                t = 1.0 / (abs(theta) + sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / sqrt(t * t + 1.0)
                s = t * c
                for k in range(m):
                    akp, akq = A[k * m + p], A[k * m + q]
                    A[k * m + p] = c * akp - s * akq
                    A[k * m + q] = s * akp + c * akq
                for k in range(m):
                    akp, akq = A[p * m + k], A[q * m + k]
                    A[p * m + k] = c * akp - s * akq
                    A[q * m + k] = s * akp + c * akq
                for k in range(m):
                    vkp, vkq = V[k * m + p], V[k * m + q]
                    V[k * m + p] = c * vkp - s * vkq
                    V[k * m + q] = s * vkp + c * vkq


cdef inline void psd_solve(double* A, int m, double* b, bint definite) noexcept nogil:
    """b = A^+ b in place for a symmetric positive semi-definite m x m A (m <= 6).

    Cholesky when the caller knows A to be safely positive definite; otherwise the
    pseudo-inverse through A's eigen-decomposition, eigenvalues below eps * m * max
    dropped (numpy lstsq's default cutoff). A is overwritten.
    """
    cdef double V[36]
    cdef double y[6]
    cdef double lam_max = 0.0, cutoff, acc
    cdef int i, j
    if definite and cholesky(A, m):
        cholesky_solve(A, m, b)
        return
    jacobi_eig(A, m, V)
    for i in range(m):
        if A[i * m + i] > lam_max:
            lam_max = A[i * m + i]
    cutoff = 2.220446049250313e-16 * m * lam_max
    for j in range(m):
        acc = 0.0
        if A[j * m + j] > cutoff:
            for i in range(m):
                acc += V[i * m + j] * b[i]
            acc /= A[j * m + j]
        y[j] = acc
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += V[i * m + j] * y[j]
        b[i] = acc
