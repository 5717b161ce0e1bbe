# cython: language_level=3
# core.limits.LimitGuard's push and damp at pointers, for the compiled loop (loop.pyx).


cdef inline void limit_push(Py_ssize_t n, bint active, double gain, const double* zone_lo,
                            const double* zone_hi, const double* q, double* u0) noexcept:
    """LimitGuard.push: u0 (n) = -gain grad H, out of the joint-limit zones."""
    cdef Py_ssize_t j
    cdef double below, above
    for j in range(n):
        if not active:
            u0[j] = 0.0
            continue
        below = q[j] - zone_lo[j]
        below = below if below < 0.0 else 0.0
        above = q[j] - zone_hi[j]
        above = above if above > 0.0 else 0.0
        u0[j] = -gain * (below + above)


cdef inline void limit_damp(Py_ssize_t n, bint active, double rate, const double* stop_lo,
                            const double* stop_hi, double* u_arm,
                            const double* q) noexcept:
    """LimitGuard.damp: each joint's speed towards a limit bounded, in place."""
    cdef Py_ssize_t j
    cdef double top, bottom
    if not active:
        return
    for j in range(n):
        top = rate * (stop_hi[j] - q[j])
        bottom = rate * (stop_lo[j] - q[j])
        if u_arm[j] < bottom:
            u_arm[j] = bottom
        if u_arm[j] > top:
            u_arm[j] = top
