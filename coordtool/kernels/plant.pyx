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


cdef class ArmLag:
    """The arm's joints: saturation, exact first-order lag and limits, in place on q, qd.

    Args:
        q, qd: (n,) joint positions and velocities, updated in place by step().
        qd_max, q_min, q_max: (n,) limits.
        dt: control period; gain: integral of the lag's decay over dt; decay: the decay.
        ideal: the joints follow the command at once.
    """

    cdef double[::1] q, qd
    cdef const double[::1] qd_max, q_min, q_max
    cdef double dt, gain, decay
    cdef bint ideal

    def __init__(self, double[::1] q, double[::1] qd, const double[::1] qd_max,
                 const double[::1] q_min, const double[::1] q_max, double dt, double gain,
                 double decay, bint ideal):
        self.q, self.qd, self.qd_max, self.q_min, self.q_max = q, qd, qd_max, q_min, q_max
        self.dt, self.gain, self.decay, self.ideal = dt, gain, decay, ideal

    def step(self, const double[::1] u_cmd, Py_ssize_t offset):
        """Advance q, qd over dt under the joint command u_cmd[offset:offset + n].

        The command is scaled down uniformly to the velocity limits; the joints stop at
        their position limits.
        """
        cdef Py_ssize_t n = self.q.shape[0], i
        cdef double ratio = 0.0, r, u, qi
        for i in range(n):
            r = fabs(u_cmd[offset + i]) / self.qd_max[i]
            if r > ratio:
                ratio = r
        for i in range(n):
            u = u_cmd[offset + i] / ratio if ratio > 1.0 else u_cmd[offset + i]
            if self.ideal:
                qi = self.q[i] + u * self.dt
                self.qd[i] = u
            else:
                qi = self.q[i] + u * self.dt + (self.qd[i] - u) * self.gain
                self.qd[i] = u + (self.qd[i] - u) * self.decay
            if qi < self.q_min[i]:
                qi = self.q_min[i]
                self.qd[i] = 0.0
            elif qi > self.q_max[i]:
                qi = self.q_max[i]
                self.qd[i] = 0.0
            self.q[i] = qi
