"""sample_logs/: each container replays to the same inputs; small; identify finds the blockage."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coordtool.core.settings import ControllerSettings
from coordtool.logs import LogFormat, ReadOptions, read_recording
from coordtool.replay.identify import identify_recording
from coordtool.replay.inputs import ReplaySettings, replay_inputs

SAMPLES = Path(__file__).parents[1] / "sample_logs"
FILES = {
    "spaceball.mcap": LogFormat.MCAP,
    "spaceball.bag": LogFormat.ROS1_BAG,
    "spaceball_ros2": LogFormat.ROS2_BAG,
}


@pytest.fixture(scope="module")
def recordings(robot):
    return {name: read_recording(SAMPLES / name, ReadOptions.for_robot(robot)) for name in FILES}


@pytest.mark.parametrize("name", sorted(FILES))
def test_each_sample_is_small_and_replays(recordings, robot, name):
    path = SAMPLES / name
    size = sum(p.stat().st_size for p in path.rglob("*")) if path.is_dir() else path.stat().st_size
    assert size < 2_000_000
    rec = recordings[name]
    assert rec.format is FILES[name]
    assert rec.commands.topic == "/spacenav/twist" and rec.arm is not None
    replay = replay_inputs(rec, robot, ReplaySettings())
    assert replay.inputs.window_s == pytest.approx((0.0, 10.0), abs=1e-6)
    trace = replay.recorded(robot, ControllerSettings())
    assert trace is not None and trace.steps > 900
    assert np.all(np.isfinite(trace.e_contour)) and trace.e_contour.max() < 0.2


def test_the_three_containers_hold_the_same_session(recordings, robot):
    inputs = [replay_inputs(r, robot, ReplaySettings()).inputs for r in recordings.values()]
    for other in inputs[1:]:
        np.testing.assert_array_equal(other.commands.twist, inputs[0].commands.twist)
        np.testing.assert_allclose(other.initial.q, inputs[0].initial.q, atol=1e-12)


@pytest.mark.slow
def test_identify_finds_the_sample_plant_and_blockage(recordings, robot):
    found = identify_recording(recordings["spaceball.mcap"], robot)
    assert found.tau_base_s.value == pytest.approx(0.5, rel=0.1)
    assert found.turning_efficiency.value == pytest.approx(0.8, rel=0.1)
    assert found.tau_arm_s.value == pytest.approx(0.02, rel=0.1)
    (block,) = found.blocks
    assert abs(block.start_s - 4.0) <= 0.1 and abs(block.end_s - 5.0) <= 0.1
