"""The paper's claims as tests that can fail, on the built-in scenarios and the default plant."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.settings import PlantSettings
from coordtool.results.directory import RunResult, run
from coordtool.scenarios import build_inputs, load_scenario

pytestmark = pytest.mark.slow  # the paper's claims over whole scenarios

ARM_REFERENCES = ("plan", "world")  # eq. 16 as printed (the default), and the option


def _run(
    robot, name: str, *, ideal: bool = False, events=None, seed=None, arm_reference: str = "plan"
) -> RunResult:
    scenario = load_scenario(name)
    inputs = build_inputs(scenario, robot, events=events, seed=seed)
    plant = scenario.plant.as_ideal() if ideal else scenario.plant
    control = replace(scenario.controller, arm_reference=arm_reference)
    return run(robot, plant, control, inputs)


def _at(trace, t_s: float) -> int:
    return int(np.searchsorted(trace.t_s, t_s - 1e-9))


@pytest.fixture(scope="module", params=ARM_REFERENCES)
def straight(robot, request) -> RunResult:
    return _run(robot, "straight-line", arm_reference=request.param)


def test_claim1_ideal_plant_controllers_are_equivalent(robot):
    """The paper: "equivalent to the traditional task-level control methods" without events."""
    for name in ("straight-line", "spaceball"):
        result = _run(robot, name, ideal=True)
        trad, perc = result.traces
        n = min(trad.steps, perc.steps)
        assert np.abs(trad.pose[:n, :3] - perc.pose[:n, :3]).max() < 1e-3
        for m in result.metrics.values():
            assert m.pos_max_m < 5e-3


def test_claim2_perceptive_tracks_better_and_waits_for_the_blocked_base(straight):
    trad, perc = straight.traces
    mt, mp = straight.metrics["traditional"], straight.metrics["perceptive"]
    assert mp.pos_rms_m < mt.pos_rms_m
    assert mp.yaw_rms_rad < mt.yaw_rms_rad
    # last 0.5 s of the blockage: the perceptive end-effector and s* stand still
    i0, i1 = _at(perc, 7.5), _at(perc, 8.0)
    moved = np.linalg.norm(perc.pose[i0 : i1 + 1, :3] - perc.pose[i0, :3], axis=1).max()
    assert moved < 1e-3
    assert np.ptp(perc.s_star[i0 : i1 + 1]) == 0.0
    # while the traditional error keeps growing
    assert trad.e_pos[_at(trad, 8.0)] >= trad.e_pos[_at(trad, 7.0)] + 0.01
    # and after the obstacle the perceptive run resumes by itself and completes the path
    assert perc.s_star[-1] > perc.s_star[i1] + 0.1
    assert mp.path_completed >= 0.999


def test_claim3_both_blocked_traditional_commands_grow_perceptive_stay(robot):
    events = (BlockEvent(BlockTarget.BASE, 6.5, 8.0), BlockEvent(BlockTarget.ARM, 6.5, 8.0))
    result = _run(robot, "straight-line", events=events)
    for trace in result.traces:
        # the blockage's start as a controller sees it: the first measurement taken after
        # the robot stopped (the command at 6.5 s was computed before anything happened)
        i0, i1 = _at(trace, 6.5) + 1, _at(trace, 8.0) - 1
        start, end = np.linalg.norm(trace.u[i0]), np.linalg.norm(trace.u[i1])
        if trace.controller == "traditional":
            assert end >= 2.0 * start
        else:
            peak = np.linalg.norm(trace.u[i0 : i1 + 1], axis=1)
            assert np.all(np.abs(peak - start) <= 0.2 * start)


@pytest.mark.parametrize("arm_reference", ARM_REFERENCES)
def test_claim4_spaceball_median_over_five_seeds(robot, arm_reference):
    ratios = []
    for seed in range(5):
        m = _run(robot, "spaceball", seed=seed, arm_reference=arm_reference).metrics
        ratios.append(m["perceptive"].pos_rms_m / m["traditional"].pos_rms_m)
    assert np.median(ratios) < 1.0


def test_default_plant_is_inside_the_allowed_ranges():
    s = PlantSettings()
    assert 0.3 <= s.tau_base_s <= 1.0 and 0.7 <= s.turning_efficiency <= 0.95
    assert 0.01 <= s.tau_arm_s <= 0.05
