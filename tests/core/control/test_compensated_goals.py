"""Issue 14's goals for the compensated controller, over seeds 0-9 (default plant and gains)."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.control import COMPENSATED, PERCEPTIVE, TRADITIONAL
from coordtool.core.loop import simulate
from coordtool.core.metrics import ControllerMetrics, controller_metrics, time_reference
from coordtool.core.trace import ControllerTrace
from coordtool.scenarios import build_inputs, load_scenario

pytestmark = pytest.mark.slow  # whole scenarios, ten seeds

ALL = (TRADITIONAL, PERCEPTIVE, COMPENSATED)
SEEDS = range(10)
Run = tuple[dict[str, ControllerTrace], dict[str, ControllerMetrics]]


def _run(
    robot,
    scenario: str,
    seed: int = 0,
    controllers: tuple[str, ...] = ALL,
    *,
    ideal: bool = False,
    events=None,
    plant_over: dict | None = None,
    control_over: dict | None = None,
) -> Run:
    sc = load_scenario(scenario)
    inputs = build_inputs(sc, robot, events=events, seed=seed)
    plant = sc.plant.as_ideal() if ideal else replace(sc.plant, **(plant_over or {}))
    control = replace(sc.controller, **(control_over or {}))
    traces = simulate(robot, plant, control, inputs, controllers=controllers)
    ref = time_reference(robot, control, inputs, max(tr.steps for tr in traces))
    metrics = {tr.controller: controller_metrics(tr, inputs.window_s, ref, robot) for tr in traces}
    return {tr.controller: tr for tr in traces}, metrics


def _at(trace: ControllerTrace, t_s: float) -> int:
    return int(np.searchsorted(trace.t_s, t_s - 1e-9))


@pytest.fixture(scope="module")
def spaceball(robot) -> dict[int, Run]:
    return {seed: _run(robot, "spaceball", seed) for seed in SEEDS}


@pytest.fixture(scope="module")
def straight(robot) -> dict[int, Run]:
    return {seed: _run(robot, "straight-line", seed) for seed in SEEDS}


def test_spaceball_below_both_others_in_contour_and_time_error_every_seed(spaceball):
    for seed, (_, m) in spaceball.items():
        comp = m[COMPENSATED]
        for other in (TRADITIONAL, PERCEPTIVE):
            assert comp.contour_rms_m < m[other].contour_rms_m, (seed, other)
            assert comp.time_pos_rms_m < m[other].time_pos_rms_m, (seed, other)


def test_spaceball_lag_and_tail_every_seed(spaceball):
    for seed, (_, m) in spaceball.items():
        comp = m[COMPENSATED]
        assert comp.lag_max_s < 1.5, seed
        assert comp.tail_s is not None and comp.tail_s < 3.0, seed
        assert comp.path_completed >= 0.999, seed


def test_straight_line_keeps_the_perceptive_advantage_and_stops_with_the_base(straight):
    for seed, (traces, m) in straight.items():
        trad, perc, comp = m[TRADITIONAL], m[PERCEPTIVE], m[COMPENSATED]
        assert comp.pos_rms_m / trad.pos_rms_m <= perc.pos_rms_m / trad.pos_rms_m, seed
        assert comp.yaw_rms_rad / trad.yaw_rms_rad <= perc.yaw_rms_rad / trad.yaw_rms_rad, seed
        tr = traces[COMPENSATED]
        # the base is blocked 6.5-8.0 s: over its last 0.5 s nothing moves, s* stands
        i0, i1 = _at(tr, 7.5), _at(tr, 8.0)
        moved = np.linalg.norm(tr.pose[i0 : i1 + 1, :3] - tr.pose[i0, :3], axis=1).max()
        assert moved < 1e-3, seed
        assert np.ptp(tr.s_star[i0 : i1 + 1]) < 1e-6, seed
        # the operator went on meanwhile; afterwards the robot resumes and completes
        assert tr.s_d[i1] > tr.s_star[i1] + 0.1
        assert comp.path_completed >= 0.999 and comp.tail_s is not None, seed


@pytest.mark.parametrize("seed", SEEDS)
def test_both_blocked_commands_stay_within_20_percent_of_the_unblocked_peak(robot, seed):
    """Claim 3's scenario: base and arm blocked 6.5-8.0 s; the command does not grow."""
    events = (BlockEvent(BlockTarget.BASE, 6.5, 8.0), BlockEvent(BlockTarget.ARM, 6.5, 8.0))
    traces, _ = _run(robot, "straight-line", seed, (COMPENSATED,), events=events)
    tr = traces[COMPENSATED]
    # as in tests/core/test_claims.py: from the first measurement after the robot stopped
    i0, i1 = _at(tr, 6.5) + 1, _at(tr, 8.0) - 1
    norm = np.linalg.norm(tr.u, axis=1)
    unblocked = np.r_[norm[: i0 - 1], norm[i1 + 2 :]].max()
    assert norm[i0 : i1 + 1].max() <= 1.2 * unblocked
    # no windup: the command during the blockage stays within 20 % of its first value
    assert np.all(np.abs(norm[i0 : i1 + 1] - norm[i0]) <= 0.2 * norm[i0])


@pytest.mark.parametrize("scenario", ["straight-line", "spaceball"])
def test_ideal_plant_equal_to_the_others_within_one_percent(robot, scenario):
    """Claim 1 for the third controller: the same end-effector path, within 1 % of its length."""
    traces, m = _run(robot, scenario, ideal=True)
    comp = traces[COMPENSATED]
    length = comp.s_d[-1]
    for other in (TRADITIONAL, PERCEPTIVE):
        tr = traces[other]
        n = min(tr.steps, comp.steps)
        gap = np.linalg.norm(tr.pose[:n, :3] - comp.pose[:n, :3], axis=1).max()
        assert gap < 0.01 * length, other
        assert abs(m[COMPENSATED].path_completed - m[other].path_completed) < 0.01
    assert m[COMPENSATED].pos_max_m < 5e-3  # claim 1's bound for the other two
    assert m[COMPENSATED].contour_max_m < 1e-3


def test_straight_line_at_low_gains_the_lead_gives_the_arms_reach_back(robot):
    """k = 2: without the reach bound of C5 the catch-up after the blockage stretched the
    arm to a singularity (manipulability 2e-4, contour 190 mm) and the whole-command
    saturation then slowed the base too."""
    over = {"k_r": 2.0, "k_b": 2.0, "k_a": 2.0}
    _, m = _run(robot, "straight-line", 0, (TRADITIONAL, COMPENSATED), control_over=over)
    w0 = robot.manipulability(robot.arm(robot.home).J_a)
    assert m[COMPENSATED].manipulability_min > 0.05 * w0  # without the bound: 0.002 w0
    assert m[COMPENSATED].pos_rms_m < m[TRADITIONAL].pos_rms_m
    assert m[COMPENSATED].contour_max_m < m[TRADITIONAL].contour_max_m


CORNERS = list(itertools.product((2.0, 10.0), (2.0, 10.0), (0.3, 1.0), (0.7, 1.0)))


@pytest.mark.parametrize(("k_b", "k_a", "tau_b", "eta"), CORNERS)
def test_stable_at_the_corners_of_the_documented_ranges(robot, k_b, k_a, tau_b, eta):
    """Gains k_b, k_a in [2, 10] (the sensitivity study's) and the plant's allowed tau_b, eta."""
    plant_over = {"tau_base_s": tau_b, "turning_efficiency": eta}
    control_over = {"k_b": k_b, "k_a": k_a}
    traces, m = _run(
        robot, "spaceball", 0, (COMPENSATED,), plant_over=plant_over, control_over=control_over
    )
    tr, comp = traces[COMPENSATED], m[COMPENSATED]
    assert np.all(np.isfinite(tr.u)) and np.all(np.isfinite(tr.pose))
    assert comp.path_completed >= 0.999 and comp.tail_s is not None
    assert comp.contour_max_m < 0.05
    assert comp.cmd_wheel_peak_rad_s <= robot.wheel_speed_limit + 1e-9
