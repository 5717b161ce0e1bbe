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
