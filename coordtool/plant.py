"""The simulated robot: a slow, error-prone skid-steer base and a fast, precise arm (Sec. IV)."""

from __future__ import annotations

import numpy as np

from coordtool.config import PlantSettings
from coordtool.control.base import Measurement
from coordtool.kinematics import MobileManipulator, integrate_arc, integrate_base

__all__ = ["Plant", "saturate"]


def saturate(u: np.ndarray, limit: np.ndarray | float) -> np.ndarray:
    """Scale a velocity vector down uniformly so that no element exceeds its limit.

    Uniform scaling keeps the direction of motion (the base's curvature, the arm's
    end-effector direction) instead of distorting it element by element.
    """
    ratio = float((np.abs(u) / limit).max())
    return u / ratio if ratio > 1.0 else u


class Plant:
    """Actuator lags, turning error, slip, saturation and obstacles; seeded, reproducible.

    Base: wheel speeds follow the (saturated) command with a first-order lag tau_b,
    integrated exactly; the body moves with v = r (w_l + w_r) / 2 and
    omega = eta r (w_r - w_l) / W (eta: turning efficiency), each scaled by seeded slip
    noise, along exact unicycle arcs on `substeps` sub-steps. Arm: joint velocities follow
    with a lag tau_a, integrated exactly, clamped to the joint limits. A blocked subsystem
    does not move and its actuators stall (their velocity state is zero).
    """

    def __init__(
        self,
        robot: MobileManipulator,
        settings: PlantSettings,
        base: np.ndarray,
        q: np.ndarray,
        dt_s: float,
        seed: int,
    ) -> None:
        self.robot = robot
        self.settings = settings
        self.dt_s = dt_s
        self.base = np.asarray(base, dtype=float).copy()
        self.d_b = 0.0
        self.q = np.asarray(q, dtype=float).copy()
        self.wheel = np.zeros(2)  # actual wheel speeds [rad/s]
        self.qd = np.zeros(robot.n_joints)  # actual joint velocities [rad/s]
        self._rng = np.random.default_rng(seed)
        self._ideal = settings.ideal
        n = settings.substeps
        self._h = dt_s / n
        self._n_sub = n
        if not self._ideal:
            tb, ta = settings.tau_base_s, settings.tau_arm_s
            self._decay_b = np.exp(-self._h / tb)
            self._mean_b = tb / self._h * (1.0 - self._decay_b)  # mean of the decay over h
            self._decay_a = np.exp(-dt_s / ta)
            self._gain_a = ta * (1.0 - self._decay_a)  # integral of the decay over dt
        self._slip_std = np.array([settings.slip_v_std, settings.slip_omega_std])
        self._slip = not self._ideal and bool(self._slip_std.any())
        self._no_slip = np.zeros(2)
        self._noisy = settings.measurement_noisy
        r, W = robot.wheel_radius, robot.track_width
        eta = 1.0 if self._ideal else settings.turning_efficiency
        self._half_r, self._turn = r / 2, eta * r / W

    def measure(self) -> Measurement:
        """The measured outputs, with the configured noise."""
        s = self.settings
        if not self._noisy:
            return Measurement(base=self.base.copy(), d_b=self.d_b, q=self.q.copy())
        rng = self._rng
        noise = rng.standard_normal(3 + self.q.size)
        base = self.base + noise[:3] * (s.base_noise_m, s.base_noise_m, s.base_noise_rad)
        return Measurement(
            base=base,
            d_b=self.d_b + noise[0] * s.base_noise_m,
            q=self.q + noise[3:] * s.joint_noise_rad,
        )

    def step(self, u_cmd: np.ndarray, blocked_base: bool, blocked_arm: bool) -> None:
        """Advance one control period under command u_cmd (2+n,)."""
        robot = self.robot
        # the wheel pair in plain floats: saturate() costs more than the arithmetic
        ul, ur = float(u_cmd[0]), float(u_cmd[1])
        ratio = max(abs(ul), abs(ur)) / robot.wheel_speed_limit
        u_b = (ul / ratio, ur / ratio) if ratio > 1.0 else (ul, ur)
        u_a = saturate(u_cmd[2:], robot.qd_max)
        slip = self._rng.standard_normal(2) * self._slip_std if self._slip else self._no_slip
        self._step_base(u_b, blocked_base, slip)
        self._step_arm(u_a, blocked_arm)

    def _step_base(self, u_b: tuple[float, float], blocked: bool, slip: np.ndarray) -> None:
        if blocked:
            self.wheel[:] = 0.0
            return
        ul, ur = u_b
        if self._ideal:
            self.wheel[:] = u_b
            v, w = self._half_r * (ul + ur), self._turn * (ur - ul)
            self.base, self.d_b = integrate_base(self.base, self.d_b, v, w, self.dt_s)
            return
        # plain floats: a handful of scalar operations per sub-step, no small arrays
        wl, wr = float(self.wheel[0]), float(self.wheel[1])
        half_r, turn = self._half_r, self._turn
        v_scale, w_scale = 1.0 + float(slip[0]), 1.0 + float(slip[1])
        mean_b, decay_b, h = self._mean_b, self._decay_b, self._h
        x, y, th = float(self.base[0]), float(self.base[1]), float(self.base[2])
        d = self.d_b
        for _ in range(self._n_sub):
            ml, mr = ul + (wl - ul) * mean_b, ur + (wr - ur) * mean_b
            wl, wr = ul + (wl - ul) * decay_b, ur + (wr - ur) * decay_b
            v = half_r * (ml + mr) * v_scale
            w = turn * (mr - ml) * w_scale
            x, y, th = integrate_arc(x, y, th, v, w, h)
            d += v * h
        self.wheel = np.array([wl, wr])
        self.base = np.array([x, y, th])
        self.d_b = d

    def _step_arm(self, u_a: np.ndarray, blocked: bool) -> None:
        if blocked:
            self.qd[:] = 0.0
            return
        if self._ideal:
            self.qd = u_a.copy()
            q = self.q + u_a * self.dt_s
        else:
            q = self.q + u_a * self.dt_s + (self.qd - u_a) * self._gain_a
            self.qd = u_a + (self.qd - u_a) * self._decay_a
        robot = self.robot
        at_limit = (q < robot.q_min) | (q > robot.q_max)
        if at_limit.any():
            q = np.clip(q, robot.q_min, robot.q_max)
            self.qd[at_limit] = 0.0
        self.q = q
