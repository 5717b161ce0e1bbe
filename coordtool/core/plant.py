"""The simulated robot: a slow, error-prone skid-steer base and a fast, precise arm (Sec. IV)."""

from __future__ import annotations

import math

import numpy as np

from coordtool.core.kinematics import MobileManipulator
from coordtool.core.settings import PlantSettings
from coordtool.core.state import Measurement
from coordtool.kernels.plant import ArmLag, BaseLag, normal_draws

__all__ = ["NormalStream", "Plant", "saturate"]


def saturate(u: np.ndarray, limit: np.ndarray | float) -> np.ndarray:
    """Scale a velocity vector down uniformly so that no element exceeds its limit.

    Uniform scaling keeps the direction of motion (the base's curvature, the arm's
    end-effector direction) instead of distorting it element by element.
    """
    ratio = float((np.abs(u) / limit).max())
    return u / ratio if ratio > 1.0 else u


class NormalStream:
    """Standard normal draws of one generator, fetched in blocks.

    A numpy Generator fills an array one value after the other, so taking the values
    from blocks gives exactly the sequence of drawing them a few at a time.
    """

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        self._rng = rng
        self._block = block
        self._buf = np.empty(0)
        self._pos = 0

    def take(self, m: int) -> np.ndarray:
        """The next m draws (a view, valid until the next call)."""
        pos = self._pos
        if pos + m > self._buf.size:
            rest = self._buf[pos:]
            self._buf = np.concatenate((rest, self._rng.standard_normal(self._block + m)))
            pos = 0
        self._pos = pos + m
        return self._buf[pos : pos + m]


class Plant:
    """Actuator lags, turning error, slip, saturation and obstacles; seeded, reproducible.

    Base: wheel speeds follow the (saturated) command with a first-order lag tau_b,
    integrated exactly; the body moves with v = r (w_l + w_r) / 2 and
    omega = eta r (w_r - w_l) / W (eta: turning efficiency), each scaled by seeded slip
    noise, along exact unicycle arcs on `substeps` sub-steps. Arm: joint velocities follow
    with a lag tau_a, integrated exactly, clamped to the joint limits. A blocked subsystem
    does not move and its actuators stall (their velocity state is zero).

    The state arrays (base, wheel, q, qd) are updated in place by the compiled steps;
    measure() hands out copies.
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
        self.base = np.array(base, dtype=float)
        self.d_b = 0.0
        self.q = np.array(q, dtype=float)
        if self.base.shape != (3,) or self.q.shape != (robot.n_joints,):
            raise ValueError(
                f"Plant: base has {self.base.size} values and q has {self.q.size} values; "
                f"expected 3 and {robot.n_joints}"
            )
        self.wheel = np.zeros(2)  # actual wheel speeds [rad/s]
        self.qd = np.zeros(robot.n_joints)  # actual joint velocities [rad/s]
        self._normal = NormalStream(np.random.default_rng(seed))
        ideal = settings.ideal
        h = dt_s / settings.substeps
        decay_b = mean_b = decay_a = gain_a = 0.0
        if not ideal:  # exact first-order lags: their decay over a step, and its mean
            tb, ta = settings.tau_base_s, settings.tau_arm_s
            decay_b = math.exp(-h / tb)
            mean_b = tb / h * (1.0 - decay_b)  # mean of the decay over h
            decay_a = math.exp(-dt_s / ta)
            gain_a = ta * (1.0 - decay_a)  # integral of the decay over dt
        self._slip_std = (settings.slip_v_std, settings.slip_omega_std)
        self._slip = not ideal and any(self._slip_std)
        self._noisy = settings.measurement_noisy
        r, W = robot.wheel_radius, robot.track_width
        # a differential base turns as commanded by construction; a skid-steer one slips
        exact_turns = ideal or robot.config.base.model == "differential"
        eta = 1.0 if exact_turns else settings.turning_efficiency
        self._base_lag = BaseLag(
            self.base,
            self.wheel,
            robot.wheel_speed_limit,
            r / 2,
            eta * r / W,
            mean_b,
            decay_b,
            h,
            settings.substeps,
            dt_s,
            ideal,
        )
        self._arm = ArmLag(
            self.q, self.qd, robot.qd_max, robot.q_min, robot.q_max, dt_s, gain_a, decay_a, ideal
        )

    def measure(self) -> Measurement:
        """The measured outputs, with the configured noise."""
        s = self.settings
        if not self._noisy:
            return Measurement(base=self.base.copy(), d_b=self.d_b, q=self.q.copy())
        noise = self._normal.take(3 + self.q.size)
        base = self.base + noise[:3] * (s.base_noise_m, s.base_noise_m, s.base_noise_rad)
        return Measurement(
            base=base,
            d_b=self.d_b + noise[0] * s.base_noise_m,
            q=self.q + noise[3:] * s.joint_noise_rad,
        )

    @property
    def draws_per_step(self) -> int:
        """Normal draws a step and its measurement take: the slip's 2, then 3 + n (the
        compiled loop's rule too, kernels/plant.pyx normal_draws)."""
        return normal_draws(self._slip, self._noisy, self.q.size)

    def draws(self, steps: int) -> np.ndarray:
        """The draws of the next `steps` steps and measurements, in the order step() and
        measure() take them (a view, valid until the next call): a compiled loop's."""
        return self._normal.take(steps * self.draws_per_step)

    def kernel_state(self) -> tuple[BaseLag, ArmLag, tuple[float, ...]]:
        """What a compiled loop (kernels/loop.pyx) steps in place: the lag kernels (on
        base, wheel, q, qd) and (slip, slip_v_std, slip_omega_std, noisy, base_noise_m,
        base_noise_rad, joint_noise_rad)."""
        s = self.settings
        noise = (self._slip, *self._slip_std, self._noisy, s.base_noise_m, s.base_noise_rad,
                 s.joint_noise_rad)  # fmt: skip
        return self._base_lag, self._arm, noise

    def step(self, u_cmd: np.ndarray, blocked_base: bool, blocked_arm: bool) -> None:
        """Advance one control period under command u_cmd (2+n,)."""
        v_scale = w_scale = 1.0
        if self._slip:
            e_v, e_w = self._normal.take(2).tolist()
            v_scale, w_scale = 1.0 + e_v * self._slip_std[0], 1.0 + e_w * self._slip_std[1]
        if blocked_base:
            self.wheel[:] = 0.0
        else:
            self.d_b = self._base_lag.step(u_cmd, v_scale, w_scale, self.d_b)
        if blocked_arm:
            self.qd[:] = 0.0
        else:
            self._arm.step(u_cmd, 2)
