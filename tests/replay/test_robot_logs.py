"""One session recorded as other robots record it replays to the plain log's metrics."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from coordtool.app.replay_job import ReplayOptions, replay_to_dir
from coordtool.errors import BadConfigError, MissingTopicError
from coordtool.logs import BaseFrom, ReadOptions, describe_log, read_recording
from coordtool.logs.timing import TimeRule
from coordtool.settings.robot import DEFAULT_ROBOT_TOML
from tests.support.cli import assert_one_line_error, run_cli
from tests.support.robotlogs import SHAPES, simulate_session, write_log

OTHER_NAMES = (
    *((f"arm_{i}_joint", f"arm_joint_{i}") for i in range(1, 8)),
    ("wheel_left_joint", "left_wheel_joint"),
    ("wheel_right_joint", "right_wheel_joint"),
)
NOT_COMPARED = {"plain", "prefixed-names", "two-arm-topics"}


@pytest.fixture(scope="module")
def session(robot):
    return simulate_session(robot)


@pytest.fixture(scope="module")
def logs(tmp_path_factory, session, robot) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("robot-logs")
    return {name: write_log(folder, name, session, robot) for name in SHAPES}


def _robot_toml(folder: Path) -> Path:
    """The shipped robot with a [joint_map] for the "other-names" log's joints."""
    text = DEFAULT_ROBOT_TOML.read_text().replace(
        'urdf = "msu_arm.urdf"', f'urdf = "{DEFAULT_ROBOT_TOML.parent / "msu_arm.urdf"}"'
    )
    table = "\n".join(f'"{k}" = "{v}"' for k, v in OTHER_NAMES)
    path = folder / "tiago-like.toml"
    path.write_text(f"{text}\n[joint_map]\n{table}\n")
    return path


@pytest.fixture(scope="module")
def replayed(tmp_path_factory, logs):
    out = tmp_path_factory.mktemp("replays")
    options = {
        "other-names": ReplayOptions(joint_map=OTHER_NAMES),
        "named-base": ReplayOptions(base_frame="mm/base_link"),
    }
    return {
        name: replay_to_dir(options.get(name, ReplayOptions()), path, out / name)
        for name, path in logs.items()
        if name != "two-arm-topics"
    }


@pytest.mark.parametrize(
    "name", sorted(set(SHAPES) - {"plain", "prefixed-names", "two-arm-topics"})
)
def test_each_shape_replays_to_the_plain_metrics(replayed, name):
    plain, other = replayed["plain"].result.metrics, replayed[name].result.metrics
    assert set(other) == {"traditional", "perceptive", "recorded"}
    for controller, m in plain.items():
        assert other[controller].pos_rms_m == pytest.approx(m.pos_rms_m, rel=0.01), controller
        assert other[controller].contour_rms_m == pytest.approx(m.contour_rms_m, rel=0.05)


def test_a_sim_clock_from_zero_keeps_its_first_stamps(logs, robot):
    rec = read_recording(logs["sim-time"], ReadOptions.for_robot(robot))
    assert rec.commands.t_s[0] == 0.0 and rec.arm is not None and rec.arm.t_s[0] == 0.0
    summary = describe_log(logs["sim-time"], ReadOptions.for_robot(robot))
    assert {t.rule for t in summary.times} == {TimeRule.HEADER}
    assert all(t.dropped == 0 for t in summary.times)
    assert any("clock starting at 0" in t.reason for t in summary.times)


def test_zero_stamps_among_others_are_dropped_and_counted(logs, robot, session):
    summary = describe_log(logs["some-zero-stamps"], ReadOptions.for_robot(robot))
    joints = next(t for t in summary.times if t.topic == "/joint_states")
    assert joints.rule is TimeRule.HEADER
    assert joints.dropped == session.trace.steps // 50
    rec = read_recording(logs["some-zero-stamps"], ReadOptions.for_robot(robot))
    assert rec.arm is not None and rec.arm.t_s.size == session.trace.steps - joints.dropped


def test_all_zero_stamps_take_log_times_on_one_clock(logs, robot):
    summary = describe_log(logs["zero-stamps"], ReadOptions.for_robot(robot))
    by_topic = {t.topic: t for t in summary.times}
    assert by_topic["/spacenav/twist"].rule is TimeRule.LOG
    assert "all zero" in by_topic["/spacenav/twist"].reason
    # the stamped topics move onto the recorder's clock: 0.123456789 s plus 1-3 ms later
    offset = by_topic["/joint_states"].offset_ns / 1e9
    assert 0.1244 < offset < 0.1265
    assert "shifted by +0.12" in by_topic["/joint_states"].note


def test_unstamped_twists_take_log_times(logs, robot):
    summary = describe_log(logs["twist-unstamped"], ReadOptions.for_robot(robot))
    twist = next(t for t in summary.times if t.topic == "/spacenav/twist")
    assert twist.rule is TimeRule.LOG and "no header" in twist.reason


def test_the_robot_toml_joint_map_replays_like_the_flag(tmp_path, logs, replayed, robot):
    options = ReplayOptions()
    toml = _robot_toml(tmp_path)
    from dataclasses import replace

    options = replace(options, events=replace(options.events, robot=toml))
    outcome = replay_to_dir(options, logs["other-names"], tmp_path / "out")
    assert outcome.result.metrics["recorded"] == replayed["other-names"].result.metrics["recorded"]


def test_renamed_joints_are_named_with_a_suggested_map(logs, robot):
    summary = describe_log(logs["prefixed-names"], ReadOptions.for_robot(robot))
    assert summary.replay_runs and not summary.replay_ready
    (arm,) = [m for m in summary.missing if m.startswith("arm joints")]
    assert "it names mm/arm_joint_1" in arm
    assert "try --joint-map mm/arm_joint_1=arm_joint_1" in arm
    assert "--joint-map mm/right_wheel_joint=right_wheel_joint" in arm
    outcome_notes = read_recording(logs["prefixed-names"], ReadOptions.for_robot(robot)).notes
    assert any("they look renamed" in n for n in outcome_notes)


def test_without_arm_joints_the_replay_says_exactly_why(tmp_path, logs):
    outcome = replay_to_dir(ReplayOptions(), logs["prefixed-names"], tmp_path / "out")
    assert "recorded" not in outcome.result.metrics
    assert any("no recorded entry, as the log lacks arm joint states" in n for n in outcome.notes)


def test_a_map_to_no_joint_of_the_robot_is_one_line(robot):
    with pytest.raises(BadConfigError, match=r"arm_1_joint=arm_joint_9: arm_joint_9 is no joint"):
        ReadOptions.for_robot(robot, joint_map=(("arm_1_joint", "arm_joint_9"),))
    with pytest.raises(BadConfigError, match="a=arm_joint_1: b is mapped to arm_joint_1 already"):
        ReadOptions.for_robot(robot, joint_map=(("b", "arm_joint_1"), ("a", "arm_joint_1")))


def test_wheels_only_integrates_the_base_with_a_note(logs, replayed, robot):
    notes = replayed["wheels-only"].notes
    assert any(n.startswith("base pose: integrated from the wheel joints") for n in notes)
    assert any("skid-steer base, turning efficiency 0.8" in n for n in notes)
    summary = describe_log(logs["wheels-only"], ReadOptions.for_robot(robot))
    assert summary.replay_ready


def test_base_from_wheels_on_odometry_agrees(tmp_path, logs, replayed):
    outcome = replay_to_dir(
        ReplayOptions(base_from=BaseFrom.WHEELS), logs["plain"], tmp_path / "out"
    )
    plain = replayed["plain"].result.metrics["recorded"]
    assert outcome.result.metrics["recorded"].pos_rms_m == pytest.approx(plain.pos_rms_m, rel=0.01)


@pytest.mark.parametrize(
    ("name", "base_from", "message"),
    [
        ("prefixed-names", BaseFrom.WHEELS, r"--base-from wheels: wheel joints: /joint_states nev"),
        ("wheels-only", BaseFrom.ODOM, r"--base-from odom: base pose: none \(no topic of type nav"),
        ("tf-map", BaseFrom.ODOM, r"--base-from odom: base pose: none \(no topic of type nav"),
        ("plain", BaseFrom.TF, r"--base-from tf: base pose: none \(no topic of type tf2_msgs"),
    ],
)
def test_a_missing_base_source_is_one_line(tmp_path, logs, name, base_from, message):
    with pytest.raises(MissingTopicError, match=message):
        replay_to_dir(ReplayOptions(base_from=base_from), logs[name], tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_split_joint_topics_are_found_by_their_names(logs, robot):
    rec = read_recording(logs["split-joints"], ReadOptions.for_robot(robot))
    assert rec.arm is not None and rec.arm.topic == "/arm_controller/joint_states"
    assert rec.wheels is not None and rec.wheels.topic == "/base_controller/joint_states"


def test_servo_twists_take_their_frame_from_the_header(replayed):
    assert any("in the base frame (frame_id 'base_link'" in n for n in replayed["servo-base"].notes)
    assert any("in the tool frame (frame_id 'ee_link'" in n for n in replayed["servo-tool"].notes)


def test_twists_in_the_named_base_frame_are_base_twists(tmp_path, logs, replayed):
    """The replay command on a log whose twists and /tf name the base mm/base_link: with
    --base-frame the twists are in the base frame (auto) and give the plain log's world
    twists' metrics, read in the world frame they do not; without it, and asked for base
    twists, the base pose is missing: one line naming base_link and the flag."""
    log, plain = logs["named-base"], replayed["plain"].result.metrics
    proc = run_cli("replay", log, "--base-frame", "mm/base_link", "--out", tmp_path / "a")
    assert proc.returncode == 0, proc.stderr
    assert "note: commands: in the base frame (frame_id 'mm/base_link' on /servo" in proc.stdout
    world = ("replay", log, "--base-frame", "mm/base_link", "--command-frame", "world")
    assert run_cli(*world, "--out", tmp_path / "w", in_process=True).returncode == 0
    (auto, as_world) = (
        json.loads((tmp_path / d / "metrics.json").read_text())["controllers"] for d in "aw"
    )
    for controller, m in plain.items():
        assert auto[controller]["pos_rms_m"] == pytest.approx(m.pos_rms_m, rel=1e-9)
        assert as_world[controller]["pos_rms_m"] != pytest.approx(m.pos_rms_m, rel=1e-4)
    out = tmp_path / "none"
    proc = run_cli("replay", log, "--command-frame", "base", "--out", out, in_process=True)
    assert_one_line_error(
        proc,
        f"{log}: --command-frame base needs the base pose; the log has no odometry or /tf to "
        "base_link (choose a topic with --odom-topic, or the base's frame with --base-frame)",
    )
    assert not out.exists()


def test_tf_base_under_map(logs, robot):
    rec = read_recording(logs["tf-map"], ReadOptions.for_robot(robot))
    assert rec.base is not None and (rec.base.frame_id, rec.base.topic) == ("map", "/tf")


def test_two_topics_with_the_arm_are_one_line_naming_both(tmp_path, logs):
    with pytest.raises(MissingTopicError) as err:
        replay_to_dir(ReplayOptions(), logs["two-arm-topics"], tmp_path / "out")
    assert str(err.value).endswith(
        "joints: several topics name all the joints: /arm_controller/joint_states, "
        "/teleop/joint_states; choose one with --joints-topic"
    )
    assert "\n" not in str(err.value)


def test_split_topics_by_flag(logs, robot):
    path = logs["split-joints"]
    arm_only = ReadOptions.for_robot(robot, joints_topic="/arm_controller/joint_states")
    rec = read_recording(path, arm_only)
    assert rec.wheels is not None and rec.wheels.topic == "/base_controller/joint_states"
    both = ReadOptions.for_robot(
        robot,
        joints_topic="/arm_controller/joint_states",
        wheels_topic="/arm_controller/joint_states",
    )
    assert read_recording(path, both).wheels is None  # the wheels are not where it says
    with pytest.raises(MissingTopicError, match="wheels_topic /nowhere: no such topic"):
        read_recording(path, ReadOptions.for_robot(robot, wheels_topic="/nowhere"))
