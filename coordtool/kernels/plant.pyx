# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The plant's per-step integration: base sub-steps along exact arcs, the arm's lag."""

from libc.math cimport fabs

from coordtool.kernels.checks cimport need_size


cdef class BaseLag:
    """The skid-steer base: saturation, lagged wheels, slip and exact arcs, in place.

    The wheel pair is scaled down by one factor to the speed limit. The wheel speeds
    follow it with a first-order lag over n_sub sub-steps of h (their mean over a
    sub-step drives the body, which moves along an exact arc), or at once when ideal
    (one arc over the whole period).

    Args:
        base: (3,) pose (x, y, theta); wheel: (2,) actual wheel speeds [rad/s]; both are
            updated in place by step().
        wheel_limit: wheel speed limit [rad/s]; half_r: r / 2; turn: eta r / W.
        mean_b, decay_b: the lag's mean and decay over a sub-step; h, n_sub: sub-steps.
        dt: control period; ideal: no lag.
    """

    def __init__(self, double[::1] base, double[::1] wheel, double wheel_limit, double half_r,
                 double turn, double mean_b, double decay_b, double h, int n_sub, double dt,
                 bint ideal):
        need_size(base.shape[0], 3, "BaseLag", "base")
        need_size(wheel.shape[0], 2, "BaseLag", "wheel")
        if n_sub < 1:
            raise ValueError(f"BaseLag: n_sub = {n_sub}; expected >= 1")
        self.base, self.wheel = base, wheel
        self.wheel_limit, self.half_r, self.turn = wheel_limit, half_r, turn
        self.mean_b, self.decay_b, self.h, self.n_sub = mean_b, decay_b, h, n_sub
        self.dt, self.ideal = dt, ideal

    def step(self, const double[::1] u_cmd, double v_scale, double w_scale, double d_b):
        """One period under the wheel command u_cmd[0:2] and slip factors; returns d_b."""
        if u_cmd.shape[0] < 2:
            raise ValueError(f"BaseLag.step: u_cmd has {u_cmd.shape[0]} values; expected >= 2")
        return self.step_ptr(&u_cmd[0], v_scale, w_scale, d_b)

    cdef double step_ptr(self, const double* u_cmd, double v_scale, double w_scale,
                         double d_b) noexcept:
        """step() of the wheel command at u_cmd[0:2]."""
        cdef double ul = u_cmd[0], ur = u_cmd[1]
        cdef double ratio = max(fabs(ul), fabs(ur)) / self.wheel_limit
        cdef double x = self.base[0], y = self.base[1], th = self.base[2]
        cdef double wl, wr, ml, mr, v, w, mean_b = self.mean_b, decay_b = self.decay_b
        cdef int i
        if ratio > 1.0:
            ul, ur = ul / ratio, ur / ratio
        if self.ideal:
            v, w = self.half_r * (ul + ur), self.turn * (ur - ul)
            arc(&x, &y, &th, v, w, self.dt)
            self.base[0], self.base[1], self.base[2] = x, y, th
            self.wheel[0], self.wheel[1] = ul, ur
            return d_b + v * self.dt
        wl, wr = self.wheel[0], self.wheel[1]
        for i in range(self.n_sub):
            ml, mr = ul + (wl - ul) * mean_b, ur + (wr - ur) * mean_b
            wl, wr = ul + (wl - ul) * decay_b, ur + (wr - ur) * decay_b
            v = self.half_r * (ml + mr) * v_scale
            w = self.turn * (mr - ml) * w_scale
            arc(&x, &y, &th, v, w, self.h)
            d_b += v * self.h
        self.base[0], self.base[1], self.base[2] = x, y, th
        self.wheel[0], self.wheel[1] = wl, wr
        return d_b


cpdef Py_ssize_t normal_draws(bint slip, bint noisy, Py_ssize_t n_joints) noexcept:
    """Normal draws a plant step and its measurement take: the slip's 2, then 3 + n_joints
    (base x, y, theta, then the joints) when the measurements are noisy."""
    return (2 if slip else 0) + (3 + n_joints if noisy else 0)


def arc_step(double[::1] base, double v, double omega, double dt):
    """One exact unicycle arc of the base pose (3,) in place."""
    need_size(base.shape[0], 3, "arc_step", "base")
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

    def __init__(self, double[::1] q, double[::1] qd, const double[::1] qd_max,
                 const double[::1] q_min, const double[::1] q_max, double dt, double gain,
                 double decay, bint ideal):
        cdef Py_ssize_t n = q.shape[0]
        need_size(qd.shape[0], n, "ArmLag", "qd")
        need_size(qd_max.shape[0], n, "ArmLag", "qd_max")
        need_size(q_min.shape[0], n, "ArmLag", "q_min")
        need_size(q_max.shape[0], n, "ArmLag", "q_max")
        self.q, self.qd, self.qd_max, self.q_min, self.q_max = q, qd, qd_max, q_min, q_max
        self.dt, self.gain, self.decay, self.ideal = dt, gain, decay, ideal

    def step(self, const double[::1] u_cmd, Py_ssize_t offset):
        """Advance q, qd over dt under the joint command u_cmd[offset:offset + n].

        The command is scaled down uniformly to the velocity limits; the joints stop at
        their position limits.
        """
        cdef Py_ssize_t n = self.q.shape[0]
        if offset < 0 or u_cmd.shape[0] != offset + n:
            raise ValueError(
                f"ArmLag.step: u_cmd has {u_cmd.shape[0]} values and offset {offset}; "
                f"expected offset >= 0 and {n} joint commands after it"
            )
        self.step_ptr(&u_cmd[offset])

    cdef void step_ptr(self, const double* u_cmd) noexcept:
        """step() of the n joint commands at u_cmd."""
        cdef Py_ssize_t n = self.q.shape[0], i
        cdef double ratio = 0.0, r, u, qi
        for i in range(n):
            r = fabs(u_cmd[i]) / self.qd_max[i]
            if r > ratio:
                ratio = r
        for i in range(n):
            u = u_cmd[i] / ratio if ratio > 1.0 else u_cmd[i]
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
