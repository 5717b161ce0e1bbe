"""Plant identification: known lags, turning efficiency and blockage recovered from a log."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.settings import PlantSettings
from coordtool.logs import ReadOptions, read_recording
from coordtool.replay.identify import (
    ALLOWED,
    ArmSamples,
    BaseSamples,
    identify_plant,
    identify_recording,
)
from tests.support.simlog import BLOCK, PLANT, simulate_known_plant


@pytest.fixture(scope="module")
def identified(tmp_path_factory, robot):
    out, _ = simulate_known_plant(tmp_path_factory.mktemp("identify"))
    rec = read_recording(out / "log.mcap", ReadOptions.for_robot(robot))
    return identify_recording(rec, robot)


@pytest.mark.parametrize("name", sorted(PLANT))
def test_fit_recovers_the_plant_within_ten_percent(identified, name):
    fit = getattr(identified, name)
    assert fit is not None and not fit.clamped
    assert fit.value == pytest.approx(PLANT[name], rel=0.1)


def test_the_blockage_is_found_within_a_tenth_of_a_second(identified):
    assert len(identified.blocks) == 1
    block = identified.blocks[0]
    assert block.target.value == "base"
    assert abs(block.start_s - BLOCK[0]) <= 0.1 and abs(block.end_s - BLOCK[1]) <= 0.1


def test_apply_and_lines(identified):
    plant = identified.apply(PlantSettings())
    assert plant.tau_base_s == identified.tau_base_s.value
    lines = identified.lines()
    assert any(line.startswith("identified tau_arm_s = ") for line in lines)
    assert any(line.startswith("identified block base:") for line in lines)


def _lagged_arm(tau_s: float) -> ArmSamples:
    """A joint following square-wave commands with a first-order lag, sampled at 100 Hz."""
    t = np.arange(0, 4, 0.01)
    cmd = np.where((t % 1.0) < 0.5, 0.5, -0.5)[:, None]
    q, w = np.zeros_like(cmd), 0.0
    for k in range(1, t.size):
        a = np.exp(-0.01 / tau_s)
        q[k] = q[k - 1] + cmd[k - 1] * 0.01 + (w - cmd[k - 1]) * tau_s * (1 - a)
        w = cmd[k - 1, 0] + (w - cmd[k - 1, 0]) * a
    return ArmSamples(t, q, cmd, np.array([2.0]))


def test_a_fit_outside_the_allowed_range_is_clamped_and_says_so():
    fit = identify_plant(None, _lagged_arm(0.1)).tau_arm_s
    assert fit is not None and fit.clamped
    assert fit.fit == pytest.approx(0.1, rel=0.05)
    assert fit.value == ALLOWED["tau_arm_s"][1]
    assert "clamped to [0.01, 0.05]" in fit.describe()


def test_what_the_log_lacks_is_not_fitted():
    result = identify_plant(None, None)
    assert result.fitted() == () and result.blocks == ()
    assert len(result.notes) == 2 and "plant defaults kept" in result.notes[0]


def test_allowed_ranges_are_the_plant_settings_ranges():
    for name, (lo, hi) in ALLOWED.items():
        PlantSettings(**{name: lo})
        PlantSettings(**{name: hi})
        with pytest.raises(Exception, match=name):
            PlantSettings(**{name: hi * 1.01})


def _sticky_base(seed: int = 1) -> BaseSamples:
    """Small commands a base with stiction barely follows: ~1 cm of motion in 40 s, 0.5 mm noise.

    What a robot whose base is not meant to move logs: the old rule (commanded above
    0.01 m/s and still for 0.3 s) found eight blockages in it.
    """
    rng = np.random.default_rng(seed)
    dt = 0.02
    t = np.arange(0, 40, dt)
    v_cmd = 0.015 * np.sin(2 * np.pi * t / 7.0) + 0.004 * np.sin(2 * np.pi * t / 1.3)
    w_cmd = 0.03 * np.sin(2 * np.pi * t / 5.0)
    r, W = 0.2667, 0.6735
    wheels = np.column_stack([(v_cmd - w_cmd * W / 2) / r, (v_cmd + w_cmd * W / 2) / r])
    pose = np.zeros((t.size, 3))
    x = y = th = 0.0
    for k in range(t.size):
        pose[k] = x, y, th
        v = v_cmd[k] if abs(v_cmd[k]) > 0.012 else 0.0
        w = w_cmd[k] if abs(w_cmd[k]) > 0.025 else 0.0
        x, y, th = x + 0.3 * v * np.cos(th) * dt, y + 0.3 * v * np.sin(th) * dt, th + 0.3 * w * dt
    pose[:, :2] += rng.normal(0, 0.0005, (t.size, 2))
    pose[:, 2] += rng.normal(0, 0.001, t.size)
    return BaseSamples(t, wheels, t, pose, r, W, 8.0)


def test_a_base_that_hardly_moves_has_no_blockage_and_no_fit():
    found = identify_plant(_sticky_base(), None)
    assert found.blocks == ()
    assert found.tau_base_s is not None and not found.tau_base_s.identifiable
    assert found.fitted() == ()
    assert found.apply(PlantSettings()) == PlantSettings()
    lines = found.lines()
    assert any(
        "tau_base_s: not identifiable from this log (the base hardly moved" in x for x in lines
    )
    assert any("no blockage reported" in x for x in lines)


def test_fits_carry_an_interval_holding_the_truth(identified):
    for name, true in PLANT.items():
        fit = getattr(identified, name)
        assert fit.interval is not None
        lo, hi = fit.interval
        assert lo <= fit.value <= hi and hi - lo < 0.5 * true
        assert "95 % interval" in fit.describe()
