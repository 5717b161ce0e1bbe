"""The compiled plant steps against the closed forms they integrate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coordtool.core.kinematics import integrate_arc
from coordtool.kernels.plant import ArmLag, BaseLag, arc_step


def test_arm_lag_is_the_exact_first_order_response():
    """Constant command u from rest: qd = u (1 - e^(-t/tau)), q = u (t - tau (1 - e^(-t/tau)))."""
    tau, dt, n = 0.03, 0.01, 50
    q, qd = np.zeros(3), np.zeros(3)
    decay = math.exp(-dt / tau)
    arm = ArmLag(q, qd, np.full(3, 10.0), np.full(3, -9.0), np.full(3, 9.0), dt,
                 tau * (1 - decay), decay, False)  # fmt: skip
    u = np.array([0.0, 0.0, 0.5, -1.0, 2.0])
    for _ in range(n):
        arm.step(u, 2)
    t = n * dt
    assert np.allclose(qd, u[2:] * (1 - math.exp(-t / tau)), atol=1e-12)
    assert np.allclose(q, u[2:] * (t - tau * (1 - math.exp(-t / tau))), atol=1e-12)


def test_arm_saturates_uniformly_and_stops_at_its_limits():
    q, qd = np.array([0.0, 0.995]), np.zeros(2)
    arm = ArmLag(q, qd, np.array([1.0, 4.0]), np.full(2, -1.0), np.full(2, 1.0), 0.01, 0.0,
                 0.0, True)  # fmt: skip
    arm.step(np.array([3.0, 3.0]), 0)  # ratio 3: scaled to [1, 1]
    assert q[0] == pytest.approx(0.01) and qd[0] == pytest.approx(1.0)
    assert q[1] == 1.0 and qd[1] == 0.0  # hit the upper limit


@pytest.mark.parametrize("omega", [0.0, 1e-12, 0.3, -2.0])
def test_base_sub_steps_follow_the_arcs_of_the_python_integrator(omega):
    """Lagged wheels: the kernel's sub-steps equal the same recursion in Python."""
    half_r, turn, h, n = 0.1, 0.2, 0.00125, 8
    decay = math.exp(-h / 0.5)
    mean = 0.5 / h * (1 - decay)
    ul, ur = 1.0, 1.0 + omega / turn
    base, wheel = np.array([0.3, -0.2, 0.7]), np.array([0.2, -0.1])
    lag = BaseLag(base, wheel, 100.0, half_r, turn, mean, decay, h, n, h * n, False)
    d = lag.step(np.array([ul, ur, 9.0]), 1.01, 0.98, 0.5)
    x, y, th, dd, wl, wr = 0.3, -0.2, 0.7, 0.5, 0.2, -0.1
    for _ in range(n):
        ml, mr = ul + (wl - ul) * mean, ur + (wr - ur) * mean
        wl, wr = ul + (wl - ul) * decay, ur + (wr - ur) * decay
        v, w = half_r * (ml + mr) * 1.01, turn * (mr - ml) * 0.98
        x, y, th = integrate_arc(x, y, th, v, w, h)
        dd += v * h
    assert np.allclose(base, [x, y, th], atol=1e-14) and d == pytest.approx(dd, abs=1e-14)
    assert np.allclose(wheel, [wl, wr], atol=1e-14)
    pose = np.array([0.3, -0.2, 0.7])
    arc_step(pose, 0.4, omega, 0.01)
    assert np.allclose(pose, integrate_arc(0.3, -0.2, 0.7, 0.4, omega, 0.01), atol=1e-15)


def test_the_ideal_base_saturates_uniformly_and_moves_along_one_arc():
    base, wheel = np.zeros(3), np.zeros(2)
    lag = BaseLag(base, wheel, 2.0, 0.1, 0.2, 0.0, 0.0, 0.001, 10, 0.01, True)
    d = lag.step(np.array([4.0, 3.0]), 1.0, 1.0, 0.0)  # ratio 2: wheels [2.0, 1.5]
    assert np.allclose(wheel, [2.0, 1.5])
    v, w = 0.1 * 3.5, 0.2 * -0.5
    assert np.allclose(base, integrate_arc(0.0, 0.0, 0.0, v, w, 0.01), atol=1e-15)
    assert d == pytest.approx(v * 0.01)
