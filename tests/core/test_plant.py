"""The plant: exact first-order lags, turning efficiency, blocking, limits, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.plant import Plant, saturate
from coordtool.core.settings import PlantSettings
from coordtool.errors import BadConfigError

QUIET = {"slip_v_std": 0.0, "slip_omega_std": 0.0}


def test_wheel_speed_lag_is_the_exact_first_order_response(robot):
    s = PlantSettings(tau_base_s=0.5, **QUIET)
    plant = Plant(robot, s, np.zeros(3), robot.home, 0.01, seed=0)
    u = np.zeros(9)
    u[:2] = 2.0  # straight ahead
    for _ in range(100):
        plant.step(u, False, False)
    t = 1.0
    assert plant.wheel == pytest.approx(2.0 * (1 - np.exp(-t / 0.5)), abs=1e-12)
    # distance = r * integral of the wheel speed = r * 2 (t - tau (1 - e^{-t/tau}))
    expected = robot.wheel_radius * 2.0 * (t - 0.5 * (1 - np.exp(-t / 0.5)))
    assert plant.d_b == pytest.approx(expected, rel=1e-9)
    assert plant.base[0] == pytest.approx(expected, rel=1e-9)


def test_arm_lag_integrates_exactly(robot):
    s = PlantSettings(tau_arm_s=0.02, **QUIET)
    plant = Plant(robot, s, np.zeros(3), robot.home, 0.01, seed=0)
    u = np.zeros(9)
    u[2] = 0.5
    for _ in range(10):
        plant.step(u, False, False)
    t, tau = 0.1, 0.02
    assert plant.q[0] - robot.home[0] == pytest.approx(
        0.5 * (t - tau * (1 - np.exp(-t / tau))), rel=1e-12
    )


def test_turning_efficiency_turns_less_than_commanded(robot):
    s = PlantSettings(turning_efficiency=0.8, **QUIET)
    plant = Plant(robot, s, np.zeros(3), robot.home, 0.01, seed=0)
    u = np.zeros(9)
    u[:2] = (-1.0, 1.0)
    for _ in range(500):
        plant.step(u, False, False)
    ideal = Plant(robot, PlantSettings(ideal=True), np.zeros(3), robot.home, 0.01, seed=0)
    for _ in range(500):
        ideal.step(u, False, False)
    lagged = 2 * robot.wheel_radius / robot.track_width * (5.0 - 0.5 * (1 - np.exp(-10)))
    assert plant.base[2] == pytest.approx(0.8 * lagged, rel=1e-9)
    assert ideal.base[2] == pytest.approx(2 * robot.wheel_radius / robot.track_width * 5.0)


def test_blocked_subsystem_does_not_move(robot):
    plant = Plant(robot, PlantSettings(), np.zeros(3), robot.home, 0.01, seed=3)
    u = np.full(9, 0.5)
    for _ in range(20):
        plant.step(u, False, False)
    base, q = plant.base.copy(), plant.q.copy()
    for _ in range(50):
        plant.step(u, True, False)
    assert np.array_equal(plant.base, base) and not np.array_equal(plant.q, q)
    q = plant.q.copy()
    for _ in range(50):
        plant.step(u, True, True)
    assert np.array_equal(plant.base, base) and np.array_equal(plant.q, q)
    assert np.all(plant.wheel == 0) and np.all(plant.qd == 0)


def test_saturation_keeps_direction_and_limits(robot):
    u = np.array([3.0, -12.0])
    out = saturate(u, 8.0)
    assert np.abs(out).max() == pytest.approx(8.0)
    assert out[0] / out[1] == pytest.approx(u[0] / u[1])
    plant = Plant(robot, PlantSettings(ideal=True), np.zeros(3), robot.home, 0.01, seed=0)
    cmd = np.zeros(9)
    cmd[2] = 100.0
    for _ in range(400):
        plant.step(cmd, False, False)
    assert plant.qd[0] == 0.0 and plant.q[0] == pytest.approx(robot.q_max[0])


def test_seeded_runs_are_bit_for_bit_reproducible(robot):
    s = PlantSettings(base_noise_m=0.001, joint_noise_rad=0.001)
    runs = []
    for _ in range(2):
        plant = Plant(robot, s, np.zeros(3), robot.home, 0.01, seed=42)
        trail = []
        for k in range(100):
            plant.step(np.full(9, 0.3 * np.sin(k / 10)), False, False)
            trail.append(np.concatenate([plant.measure().base, plant.measure().q]))
        runs.append(np.array(trail))
    assert np.array_equal(runs[0], runs[1])
    other = Plant(robot, s, np.zeros(3), robot.home, 0.01, seed=43)
    other.step(np.full(9, 0.3), False, False)
    assert not np.array_equal(other.base, runs[0][0][:3])


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("tau_base_s", 0.1),
        ("tau_base_s", 1.5),
        ("turning_efficiency", 0.5),
        ("tau_arm_s", 0.2),
        ("turning_efficiency", float("nan")),
    ],
)
def test_plant_outside_the_allowed_ranges_is_refused(field, value):
    with pytest.raises(BadConfigError, match=field):
        PlantSettings(**{field: value})


def test_normal_draws_in_blocks_are_the_one_at_a_time_sequence():
    from coordtool.core.plant import NormalStream

    one_at_a_time = np.random.default_rng(7)
    expected = [one_at_a_time.standard_normal(m) for m in (2, 10, 2, 10) * 800]
    stream = NormalStream(np.random.default_rng(7), block=100)
    for want in expected:
        assert np.array_equal(stream.take(want.size), want)


def _arc(x: float, y: float, th: float, v: float, w: float, t: float):
    """The unicycle's exact motion over t with v, w held, in closed form."""
    if abs(w * t) < 1e-9:  # the chord along the mean heading: exact to O((w t)^3)
        mid = th + 0.5 * w * t
        return x + v * t * np.cos(mid), y + v * t * np.sin(mid), th + w * t
    return (
        x + v / w * (np.sin(th + w * t) - np.sin(th)),
        y - v / w * (np.cos(th + w * t) - np.cos(th)),
        th + w * t,
    )


@pytest.mark.parametrize("omega", [0.0, 1e-12, 0.3, -2.0])
def test_base_sub_steps_are_exact_arcs_of_the_mean_wheel_speeds(robot, omega):
    """Lagged wheels from a moving start, with slip: the same recursion written out."""
    s = PlantSettings(tau_base_s=0.5, turning_efficiency=0.8, slip_v_std=0.02, slip_omega_std=0.05)
    plant = Plant(robot, s, np.array([0.3, -0.2, 0.7]), robot.home, 0.01, seed=7)
    plant.wheel[:] = (0.2, -0.1)  # in place: the plant integrates this array
    plant.d_b = 0.5
    half_r, turn = robot.wheel_radius / 2, 0.8 * robot.wheel_radius / robot.track_width
    ul, ur = 1.0, 1.0 + omega / turn
    plant.step(np.concatenate(([ul, ur], np.zeros(robot.n_joints))), False, False)
    e_v, e_w = np.random.default_rng(7).standard_normal(2)  # the plant's first two draws
    h, tau = 0.01 / s.substeps, 0.5
    decay = np.exp(-h / tau)
    mean = tau / h * (1 - decay)  # mean of the decay over a sub-step
    x, y, th, d, wl, wr = 0.3, -0.2, 0.7, 0.5, 0.2, -0.1
    for _ in range(s.substeps):
        ml, mr = ul + (wl - ul) * mean, ur + (wr - ur) * mean
        wl, wr = ul + (wl - ul) * decay, ur + (wr - ur) * decay
        v = half_r * (ml + mr) * (1 + 0.02 * e_v)
        w = turn * (mr - ml) * (1 + 0.05 * e_w)
        x, y, th = _arc(x, y, th, v, w, h)
        d += v * h
    assert np.allclose(plant.base, [x, y, th], atol=1e-14)
    assert plant.d_b == pytest.approx(d, abs=1e-14)
    assert np.allclose(plant.wheel, [wl, wr], atol=1e-14)


def test_the_ideal_base_saturates_uniformly_and_moves_along_one_arc(robot):
    plant = Plant(robot, PlantSettings(ideal=True), np.zeros(3), robot.home, 0.01, seed=0)
    limit = robot.wheel_speed_limit
    u = np.zeros(robot.n_u)
    u[:2] = (2 * limit, 1.5 * limit)  # ratio 2: wheels (limit, 0.75 limit)
    plant.step(u, False, False)
    assert np.allclose(plant.wheel, [limit, 0.75 * limit])
    v, w = robot.J_bu @ plant.wheel
    assert np.allclose(plant.base, _arc(0.0, 0.0, 0.0, v, w, 0.01), atol=1e-15)
    assert plant.d_b == pytest.approx(v * 0.01)


def test_the_arm_saturates_uniformly_and_stops_at_its_limits(robot):
    q0 = robot.home.copy()
    q0[1] = robot.q_max[1] - 0.005
    plant = Plant(robot, PlantSettings(ideal=True), np.zeros(3), q0, 0.01, seed=0)
    u = np.zeros(robot.n_u)
    u[2:4] = 3 * robot.qd_max[:2]  # ratio 3: scaled to the limits
    plant.step(u, False, False)
    assert plant.qd[0] == pytest.approx(robot.qd_max[0])
    assert plant.q[0] == pytest.approx(q0[0] + 0.01 * robot.qd_max[0])
    assert plant.q[1] == robot.q_max[1] and plant.qd[1] == 0.0  # hit the upper limit
    assert np.array_equal(plant.q[2:], q0[2:])
