"""r^d(t) block by block: the compiled block advance gives the Python loop's poses, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.control.reference import DesiredPath, desired_path_from
from coordtool.core.metrics.reference import (
    RELEASE_EVERY,
    RELEASE_KEEP,
    TimeReferenceStream,
    time_reference,
)
from coordtool.core.state import Measurement
from coordtool.scenarios import build_inputs, load_scenario


def _python_rows(path: DesiredPath, twists: np.ndarray, dt: float, a: int, every: int, keep: int):
    """The loop TimeReferenceStream.rows ran in Python: pose, advance, release rule."""
    p, R = np.empty((twists.shape[0], 3)), np.empty((twists.shape[0], 3, 3))
    for i, k in enumerate(range(a, a + twists.shape[0])):
        p[i], R[i] = path.p, path.R
        path.advance(twists[i], dt)
        if k % every == every - 1:
            path.release_before(len(path) - keep)
    return p, R


def _first_kept(path: DesiredPath) -> int:
    """The first node a path still has (those before it were released)."""
    for k in range(len(path)):
        try:
            path.pose_at(k, 0.0)
        except IndexError:
            continue
        return k
    return len(path)


@pytest.fixture(scope="module")
def spaceball(robot):
    scenario = load_scenario("spaceball")
    return scenario, build_inputs(scenario, robot, duration_s=120.0)


def _path(robot, scenario, inputs) -> DesiredPath:
    initial = Measurement(inputs.initial.base, 0.0, inputs.initial.q)
    return desired_path_from(robot, scenario.controller, initial, inputs.window_s[0])


@pytest.mark.parametrize("block", [97, 1000, 16_384])
def test_the_streams_rows_are_the_python_loops_bit_for_bit(robot, spaceball, block):
    scenario, inputs = spaceball
    dt, t0 = inputs.dt_s, inputs.window_s[0]
    steps = round((inputs.window_s[1] - t0) / dt) + 300  # past the commands' end
    stream = TimeReferenceStream(robot, scenario.controller, inputs)
    path = _path(robot, scenario, inputs)
    for a in range(0, steps, block):
        b = min(a + block, steps)
        twists = inputs.commands.sample(t0 + np.arange(a, b) * dt)
        want_p, want_R = _python_rows(path, twists, dt, a, RELEASE_EVERY, RELEASE_KEEP)
        got_p, got_R = stream.rows(a, b)
        np.testing.assert_array_equal(got_p, want_p)  # tolerance 0
        np.testing.assert_array_equal(got_R, want_R)
    assert len(stream.path) == len(path) and stream.path.length == path.length
    assert stream.path.t_s == path.t_s


def test_the_release_rule_is_the_python_loops(robot, spaceball):
    """Small release periods: the same nodes released, so the same nodes still kept."""
    scenario, inputs = spaceball
    twists = inputs.commands.sample(inputs.window_s[0] + np.arange(5000) * inputs.dt_s)
    for every, keep in ((1, 1), (7, 2), (64, 5)):
        a_path, b_path = (_path(robot, scenario, inputs) for _ in range(2))
        want = _python_rows(a_path, twists, inputs.dt_s, 3, every, keep)
        p, R = np.empty((5000, 3)), np.empty((5000, 3, 3))
        b_path.advance_rows(twists, inputs.dt_s, p, R, 3, every, keep)
        np.testing.assert_array_equal(p, want[0])
        np.testing.assert_array_equal(R, want[1])
        assert len(b_path) == len(a_path)
        first = _first_kept(a_path)
        assert first > 0 and _first_kept(b_path) == first  # the same nodes released
        for k in range(first, len(a_path)):
            np.testing.assert_array_equal(b_path.pose_at(k, 0.3)[1], a_path.pose_at(k, 0.3)[1])


def test_the_whole_reference_is_the_streams_in_blocks(robot, spaceball):
    scenario, inputs = spaceball
    whole = time_reference(robot, scenario.controller, inputs, 9000)
    stream = TimeReferenceStream(robot, scenario.controller, inputs)
    for a in range(0, 9000, 1234):
        p, R = stream.rows(a, min(a + 1234, 9000))
        np.testing.assert_array_equal(p, whole.p[a : a + 1234])
        np.testing.assert_array_equal(R, whole.R[a : a + 1234])


def test_rows_out_of_order_are_refused(robot, spaceball):
    scenario, inputs = spaceball
    stream = TimeReferenceStream(robot, scenario.controller, inputs)
    stream.rows(0, 10)
    with pytest.raises(ValueError, match=r"steps 5\.\.20 asked for after 10"):
        stream.rows(5, 20)
    p, R = stream.rows(10, 10)
    assert p.shape == (0, 3) and R.shape == (0, 3, 3)
