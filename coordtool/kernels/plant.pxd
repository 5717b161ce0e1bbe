# cython: language_level=3

cimport cython
from libc.math cimport cos, fabs, sin


@cython.cdivision(True)
cdef inline void arc(double* x, double* y, double* th, double v, double omega,
                     double dt) noexcept nogil:
    """Exact unicycle motion over dt with v and omega held (integrate_arc)."""
    cdef double dth = omega * dt, radius, mid
    if fabs(dth) > 1e-9:
        radius = v / omega
        x[0] = x[0] + radius * (sin(th[0] + dth) - sin(th[0]))
        y[0] = y[0] - radius * (cos(th[0] + dth) - cos(th[0]))
    else:  # second-order expansion of the arc: exact to rounding for tiny turns
        mid = th[0] + 0.5 * dth
        x[0] = x[0] + v * dt * cos(mid)
        y[0] = y[0] + v * dt * sin(mid)
    th[0] = th[0] + dth


cpdef Py_ssize_t normal_draws(bint slip, bint noisy, Py_ssize_t n_joints) noexcept


cdef class BaseLag:
    cdef double[::1] base, wheel
    cdef double wheel_limit, half_r, turn, mean_b, decay_b, h, dt
    cdef int n_sub
    cdef bint ideal

    cdef double step_ptr(self, const double* u_cmd, double v_scale, double w_scale,
                         double d_b) noexcept


cdef class ArmLag:
    cdef double[::1] q, qd
    cdef const double[::1] qd_max, q_min, q_max
    cdef double dt, gain, decay
    cdef bint ideal

    cdef void step_ptr(self, const double* u_cmd) noexcept
