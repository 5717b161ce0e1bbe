# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The plant's per-step integration: base sub-steps along exact arcs, the arm's lag."""

from libc.math cimport cos, fabs, sin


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


def base_substeps(double[::1] base, double[::1] wheel, double d_b, double ul, double ur,
                  double v_scale, double w_scale, double mean_b, double decay_b, double h,
                  int n_sub, double half_r, double turn):
    """Lagged wheels and slipping body over n_sub sub-steps of h; base, wheel in place.

    Per sub-step the wheel speeds decay towards the command (their mean over the
    sub-step drives the body), and the body moves along an exact arc.

    Args:
        base: (3,) pose (x, y, theta); wheel: (2,) actual wheel speeds [rad/s].
        d_b: travelled distance at the start [m].
        ul, ur: commanded wheel speeds; v_scale, w_scale: slip factors.

    Returns:
        The travelled distance at the end [m].
    """
    cdef double x = base[0], y = base[1], th = base[2]
    cdef double wl = wheel[0], wr = wheel[1], ml, mr, v, w
    cdef int i
    for i in range(n_sub):
        ml, mr = ul + (wl - ul) * mean_b, ur + (wr - ur) * mean_b
        wl, wr = ul + (wl - ul) * decay_b, ur + (wr - ur) * decay_b
        v = half_r * (ml + mr) * v_scale
        w = turn * (mr - ml) * w_scale
        arc(&x, &y, &th, v, w, h)
        d_b += v * h
    base[0], base[1], base[2] = x, y, th
    wheel[0], wheel[1] = wl, wr
    return d_b


def arc_step(double[::1] base, double v, double omega, double dt):
    """One exact unicycle arc of the base pose (3,) in place."""
    cdef double x = base[0], y = base[1], th = base[2]
    arc(&x, &y, &th, v, omega, dt)
    base[0], base[1], base[2] = x, y, th


def arm_step(double[::1] q, double[::1] qd, const double[::1] u_cmd,
             const double[::1] qd_max, const double[::1] q_min, const double[::1] q_max,
             double dt, double gain, double decay, bint ideal):
    """Saturate the joint command (n) and advance q, qd (n) in place over dt.

    The command is scaled down uniformly to the velocity limits; the joint velocities
    follow it with an exact first-order lag (gain: integral of the decay over dt), or
    at once when ideal; joints stop at their limits.
    """
    cdef int n = q.shape[0], i
    cdef double ratio = 0.0, r, u, qi
    for i in range(n):
        r = fabs(u_cmd[i]) / qd_max[i]
        if r > ratio:
            ratio = r
    for i in range(n):
        u = u_cmd[i] / ratio if ratio > 1.0 else u_cmd[i]
        if ideal:
            qi = q[i] + u * dt
            qd[i] = u
        else:
            qi = q[i] + u * dt + (qd[i] - u) * gain
            qd[i] = u + (qd[i] - u) * decay
        if qi < q_min[i]:
            qi = q_min[i]
            qd[i] = 0.0
        elif qi > q_max[i]:
            qi = q_max[i]
            qd[i] = 0.0
        q[i] = qi
