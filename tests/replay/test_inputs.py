"""Replay inputs: a recording -> the commands, initial state and recorded trace simulate uses."""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from coordtool.app.flags import OPTION_FLAGS, REPLAY_FLAGS
from coordtool.core.metrics import controller_metrics
from coordtool.core.settings import ControllerSettings
from coordtool.errors import BadConfigError, BadLogError, MissingTopicError
from coordtool.logs import (
    BaseFrom,
    BasePoseSeries,
    LogFormat,
    PoseSeries,
    ReadOptions,
    Recording,
    TwistSeries,
    read_recording,
)
from coordtool.logs.digest import log_sha256
from coordtool.replay.base_pose import resolve_base
from coordtool.replay.inputs import CommandFrame, ReplaySettings, replay_inputs, world_twists
from tests.support.simlog import simulate_known_plant


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    return simulate_known_plant(tmp_path_factory.mktemp("replay"), duration_s=3.0)


@pytest.fixture(scope="module")
def replayed(simulated, robot):
    out, _ = simulated
    rec = read_recording(out / "log.mcap", ReadOptions.for_robot(robot))
    return replay_inputs(rec, robot, ReplaySettings(seed=3))


def test_commands_and_initial_state_are_the_simulated_ones(simulated, replayed):
    _, result = simulated
    sim, rep = result.inputs, replayed.inputs
    assert rep.window_s == sim.window_s
    t = sim.commands.t_start_s + np.arange(310) * sim.dt_s
    np.testing.assert_array_equal(rep.commands.sample(t), sim.commands.sample(t))
    np.testing.assert_array_equal(rep.initial.q, sim.initial.q)
    np.testing.assert_allclose(rep.initial.base, sim.initial.base, atol=1e-12)


def test_recorded_trace_has_the_contour_errors_of_the_logged_controller(simulated, replayed, robot):
    _, result = simulated
    trace = replayed.recorded(robot, ControllerSettings())
    assert trace is not None and trace.controller == "recorded"
    mine = controller_metrics(trace, replayed.inputs.window_s, robot=robot)
    theirs = result.metrics["perceptive"]
    assert mine.contour_rms_m == pytest.approx(theirs.contour_rms_m, rel=0.02)
    assert mine.lag_max_s == pytest.approx(theirs.lag_max_s, abs=0.02)
    assert mine.path_completed == pytest.approx(theirs.path_completed, abs=1e-3)
    assert mine.cmd_wheel_peak_rad_s == pytest.approx(theirs.cmd_wheel_peak_rad_s, rel=1e-9)


def _recording(twist: np.ndarray, theta: float = 0.0, ee: np.ndarray | None = None) -> Recording:
    t = np.array([0.0, 1.0])
    base = BasePoseSeries(
        "/odom",
        "world",
        "base_link",
        t,
        np.zeros(2),
        np.zeros(2),
        np.full(2, theta),
        np.zeros(2),
        np.zeros(2),
    )
    pose = None if ee is None else PoseSeries("/ee", "world", t, np.stack([ee, ee]))
    return Recording(
        Path("x.mcap"),
        LogFormat.MCAP,
        0,
        TwistSeries("/spacenav/twist", "", t, np.stack([twist, np.zeros(6)])),
        None,
        None,
        base,
        pose,
        (),
    )


def test_base_and_tool_frames_rotate_twists_into_the_world(robot):
    twist = np.array([1.0, 0, 0, 0, 0, 1.0])
    rec = _recording(twist, theta=np.pi / 2)
    np.testing.assert_allclose(
        world_twists(rec, robot, ReplaySettings(CommandFrame.BASE, 2.0))[0],
        [0, 2.0, 0, 0, 0, 2.0],
        atol=1e-12,
    )
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # tool x along world -z
    rec = _recording(twist, ee=T)
    np.testing.assert_allclose(
        world_twists(rec, robot, ReplaySettings(CommandFrame.TOOL))[0],
        [0, 0, -1.0, 1.0, 0, 0],
        atol=1e-12,
    )
    world = world_twists(rec, robot, ReplaySettings(CommandFrame.WORLD))
    np.testing.assert_array_equal(world[0], twist)


def test_base_frame_without_a_base_pose_says_so(robot):
    rec = _recording(np.ones(6))
    rec = Recording(rec.path, rec.format, 0, rec.commands, None, None, None, None, ())
    base, tool = (ReplaySettings(f) for f in (CommandFrame.BASE, CommandFrame.TOOL))
    # named by the choices' names, or as the caller labels them (the CLI: its flags); the
    # base's frame is the one named, else base_link
    with pytest.raises(
        MissingTopicError,
        match=r"command_frame base needs the base pose; the log has no odometry or /tf to "
        r"base_link \(choose a topic with odom_topic, or the base's frame with base_frame\)$",
    ):
        world_twists(rec, robot, base)
    with pytest.raises(MissingTopicError, match="command_frame tool needs"):
        world_twists(rec, robot, tool)
    base, tool = (replace(s, labels=REPLAY_FLAGS, base_frame="mm/base_link") for s in (base, tool))
    with pytest.raises(
        MissingTopicError,
        match=r": --command-frame base needs .* or /tf to mm/base_link \(choose a topic with "
        r"--odom-topic, or the base's frame with --base-frame\)$",
    ):
        world_twists(rec, robot, base)
    with pytest.raises(MissingTopicError, match=": --command-frame tool needs"):
        world_twists(rec, robot, tool)
    with pytest.raises(BadConfigError, match=r"labels: 'frame'; expected one of command_frame"):
        ReplaySettings(labels=(("frame", "--frame"),))


def test_missing_states_default_to_home_and_origin_with_notes(robot):
    rec = _recording(np.ones(6))
    rec = Recording(rec.path, rec.format, 0, rec.commands, None, None, None, None, ())
    out = replay_inputs(rec, robot, ReplaySettings())
    np.testing.assert_array_equal(out.inputs.initial.q, robot.home)
    np.testing.assert_array_equal(out.inputs.initial.base, np.zeros(3))
    assert out.motion is None and len(out.notes) == 4
    assert out.inputs.commands.t_end_s == 1.0 and out.inputs.commands.t_s.size == 100
    # the frame's note names the choice, or its flag where the caller labels it
    assert any(n.endswith("choose with command_frame)") for n in out.notes), out.notes
    flagged = replay_inputs(rec, robot, ReplaySettings(labels=REPLAY_FLAGS))
    assert any(n.endswith("choose with --command-frame)") for n in flagged.notes), flagged.notes


def test_a_missing_base_source_names_the_choice(robot):
    rec = _recording(np.ones(6))
    rec = Recording(rec.path, rec.format, 0, rec.commands, None, None, None, None, ())
    with pytest.raises(MissingTopicError, match=r": base_from odom: base pose: none"):
        resolve_base(rec, robot, BaseFrom.ODOM, 1.0)
    flag = dict(OPTION_FLAGS)["base_from"]
    with pytest.raises(MissingTopicError, match=r": --base-from wheels: wheel joints: none"):
        resolve_base(rec, robot, BaseFrom.WHEELS, 1.0, flag)


def test_one_command_message_is_no_session(robot):
    rec = _recording(np.ones(6))
    one = TwistSeries("/spacenav/twist", "", np.array([0.5]), np.ones((1, 6)))
    rec = Recording(rec.path, rec.format, 0, one, None, None, rec.base, None, ())
    with pytest.raises(BadLogError, match="/spacenav/twist: 1 command message"):
        replay_inputs(rec, robot, ReplaySettings())


@pytest.mark.parametrize(
    ("field", "value"),
    [("scale", 0.0), ("scale", float("nan")), ("rate_hz", -1.0), ("seed", -1), ("base_frame", "/")],
)
def test_bad_settings_are_rejected(field, value):
    with pytest.raises(BadConfigError, match=f"^{field} "):
        ReplaySettings(**{field: value})


def test_sha256_of_a_bag_folder_covers_its_storage_files_in_name_order(tmp_path):
    (tmp_path / "metadata.yaml").write_text("changes")
    (tmp_path / "b_1.mcap").write_bytes(b"second")
    (tmp_path / "a_0.db3").write_bytes(b"first")
    assert log_sha256(tmp_path) == hashlib.sha256(b"firstsecond").hexdigest()
    file = tmp_path / "a_0.db3"
    assert log_sha256(file) == hashlib.sha256(b"first").hexdigest()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BadLogError, match=r"no \.db3 or \.mcap"):
        log_sha256(empty)
