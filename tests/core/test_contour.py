"""The path tracker follows the end-effector, and finds it again beyond its window; the
compiled loop steps the loop's own tracker."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from coordtool.core.compiled_loop import loop_kernel, run_kernel
from coordtool.core.contour import PathTracker
from coordtool.core.control.base import RELEASE_BEHIND
from coordtool.core.control.reference import DesiredPath
from coordtool.core.loop import COMPLETE_FRACTION, RELEASE_EVERY, REST_SPEED_MPS, ClosedLoop
from coordtool.scenarios import build_inputs, load_scenario

STEP_M = 1e-3  # one node per millimetre along x


def _straight_path(nodes: int) -> DesiredPath:
    path = DesiredPath(np.eye(4), 0.0, rho_m=0.3, window_back=5, window_ahead=200)
    for _ in range(nodes - 1):
        path.advance(np.array([0.1, 0, 0, 0, 0, 0]), 0.01)
    return path


def _at(tracker: PathTracker, node: float, t_s: float, y_m: float = 0.0):
    return tracker.update(np.array([node * STEP_M, y_m, 0.0]), np.eye(3), t_s)


def test_the_tracker_follows_an_end_effector_back_and_forth():
    tracker = PathTracker(_straight_path(1000))
    for node in (*range(0, 600, 3), *range(600, 300, -4)):  # out, then genuinely back
        contour, s, _ = _at(tracker, node + 0.5, 10.0, y_m=0.002)
        assert contour == pytest.approx(0.002, abs=1e-9)
        assert s == pytest.approx((node + 0.5) * STEP_M, abs=1e-9)


def test_an_end_effector_beyond_the_window_is_found_at_the_path_end():
    """The followed window [k - 5, k + 200] cannot reach it; the end's window can."""
    tracker = PathTracker(_straight_path(1000))
    _at(tracker, 0.0, 0.0)
    contour, s, lag = _at(tracker, 990.0, 9.9)
    assert contour < 1e-9 and s == pytest.approx(0.99)
    assert lag == pytest.approx(0.0, abs=1e-6)


def test_an_end_effector_back_at_the_front_is_found_there():
    """After going back 500 nodes, it reappears next to the furthest point reached."""
    tracker = PathTracker(_straight_path(2000))
    for node in (*range(0, 800, 4), *range(800, 300, -5)):
        _at(tracker, node, 10.0)
    contour, s, _ = _at(tracker, 805.0, 10.0)
    assert contour < 1e-9 and s == pytest.approx(0.805)


def test_the_compiled_loop_steps_the_loops_own_tracker(robot):
    """The kernel takes the ClosedLoop's tracker, not a copy: after a compiled run it holds
    the segments the Python loop's tracker holds after the same steps."""
    sc = load_scenario("spaceball")
    inputs = build_inputs(sc, robot, duration_s=4.0)
    plant = replace(sc.plant, base_noise_m=0.002, joint_noise_rad=0.001)
    loops = [
        ClosedLoop("perceptive", robot, plant, sc.controller, inputs.initial,
                   inputs.window_s[0], inputs.dt_s, inputs.seed)
        for _ in range(2)
    ]  # fmt: skip
    twists = np.tile([0.05, 0.0, 0.01, 0.0, 0.0, 0.2], (300, 1))
    blocks = [(0, twists, np.zeros((300, 2), dtype=bool))]
    kernel = loops[0].kernel()
    assert kernel is not None
    run_kernel(kernel, loops[0].plant, loops[0]._rec, blocks, 300, None)
    for twist in twists:
        loops[1].step(twist, False, False)
    compiled, python = (loop._tracker for loop in loops)
    assert compiled.k > 0 and (compiled.k, compiled.k_front) == (python.k, python.k_front)


def test_a_tracker_of_another_path_is_refused(robot):
    sc = load_scenario("straight-line")
    inputs = build_inputs(sc, robot)
    loop = ClosedLoop("traditional", robot, sc.plant, sc.controller, inputs.initial,
                      inputs.window_s[0], inputs.dt_s, inputs.seed)  # fmt: skip
    other = PathTracker(_straight_path(3))
    rules = (COMPLETE_FRACTION, REST_SPEED_MPS, RELEASE_EVERY, RELEASE_BEHIND)
    with pytest.raises(ValueError, match="the tracker follows another path"):
        loop_kernel(robot, loop.plant, loop.controller, other, loop.meas, loop.t0_s,
                    loop.dt_s, rules)  # fmt: skip
    # no tracker at all is refused before the kernel reads it
    with pytest.raises(TypeError, match="Argument 'tracker' has incorrect type"):
        loop_kernel(robot, loop.plant, loop.controller, None, loop.meas,  # type: ignore[arg-type]
                    loop.t0_s, loop.dt_s, rules)  # fmt: skip
