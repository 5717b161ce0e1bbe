"""`coordtool replay`: the round trip through simulate, and one clear line for bad logs."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from tests.support.cli import assert_one_line_error, run_cli
from tests.support.data import THIRD_PARTY

SETTINGS = ("--block", "base:0.8-1.3", "--seed", "4")


@pytest.fixture(scope="module")
def simulated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("roundtrip") / "A"
    proc = run_cli(
        "simulate", "--scenario", "straight-line", "--duration", "2", *SETTINGS, "--out", out,
        in_process=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.slow
def test_replaying_a_simulated_log_reproduces_its_metrics(simulated, tmp_path):
    out = tmp_path / "B"
    log = simulated / "log.mcap"
    proc = run_cli("replay", str(log), *SETTINGS, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "note: joints: /perceptive/joint_states" in proc.stdout
    a = json.loads((simulated / "metrics.json").read_text())
    b = json.loads((out / "metrics.json").read_text())
    assert b["source"] == str(log)
    assert b["source_sha256"] == hashlib.sha256(log.read_bytes()).hexdigest()
    assert b["window_s"] == a["window_s"] and b["events"] == a["events"]
    assert set(b["controllers"]) == {"traditional", "perceptive", "recorded"}
    for name in ("traditional", "perceptive"):
        for key, value in a["controllers"][name].items():
            if value is None or value == 0 or isinstance(value, str):
                assert b["controllers"][name][key] == value, (name, key)
            else:
                assert b["controllers"][name][key] == pytest.approx(value, rel=0.01), (name, key)
    assert sorted(p.name for p in out.iterdir()) == [
        "log.mcap",
        "metrics.json",
        "timeseries.parquet",
    ]


@pytest.mark.slow
def test_identify_prints_what_it_fitted(simulated, tmp_path):
    proc = run_cli(
        "replay", str(simulated / "log.mcap"), "--identify", "--out", str(tmp_path / "C")
    )
    assert proc.returncode == 0, proc.stderr
    assert "identified tau_base_s = " in proc.stdout
    assert "identified block base:0.8" in proc.stdout
    doc = json.loads((tmp_path / "C" / "metrics.json").read_text())
    assert doc["events"][0]["target"] == "base"


def _truncated(tmp: Path, simulated: Path) -> Path:
    data = (simulated / "log.mcap").read_bytes()
    path = tmp / "truncated.mcap"
    path.write_bytes(data[: len(data) // 2])
    return path


def _random(tmp: Path, simulated: Path) -> Path:
    path = tmp / "random.mcap"
    path.write_bytes(bytes(range(256)) * 40)
    return path


def _no_bag(tmp: Path, simulated: Path) -> Path:
    path = tmp / "folder"
    path.mkdir()
    (path / "notes.txt").write_text("not a bag")
    return path


@pytest.mark.parametrize(
    ("make", "fragments"),
    [
        (_truncated, ["truncated.mcap"]),
        (_random, ["random.mcap", "MCAP"]),
        (_no_bag, ["folder", "metadata.yaml"]),
        (lambda t, s: THIRD_PARTY / "fake_joint_state.bag", ["no spaceball topic"]),
        (lambda t, s: THIRD_PARTY / "example.bag", ["/turtle1/cmd_vel", "--twist-topic"]),
        (
            lambda t, s: THIRD_PARTY / "tilt_laser.bag",
            [
                "no measured state",
                "arm joints: no topic of type sensor_msgs/msg/JointState",
                "no transform to base_link",
            ],
        ),
    ],
    ids=[
        "truncated",
        "random",
        "no-bag",
        "no-spaceball",
        "two-twists",
        "no-robot-state",
    ],
)
def test_a_log_replay_cannot_use_is_one_line_and_nothing_written(
    simulated, tmp_path, make, fragments
):
    log = make(tmp_path, simulated)
    out = tmp_path / "out"
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = run_cli("replay", str(log), "--out", str(out), in_process=True)
    assert_one_line_error(proc, *fragments)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--command-frame", "camera"], ["--command-frame 'camera'", "world, base, tool"]),
        (["--scale", "0"], ["--scale 0.0", "positive"]),
        (["--joint-map", "arm_1_joint"], ["--joint-map 'arm_1_joint'", "LOG_NAME=URDF_NAME"]),
        (["--joint-map", "j1=arm_joint_9"], ["j1=arm_joint_9", "arm_joint_9 is no joint"]),
        (["--base-from", "gps"], ["--base-from 'gps'", "auto, odom, tf, wheels"]),
        (["--tf-rate", "0"], ["--tf-rate 0.0", "a positive number of Hz"]),
        (["--tf-rate", "1e-300"], ["--tf-rate 1e-300", "at least 1e-09"]),
        (["--base-from", "tf"], ["--base-from tf: base pose: no transform to base_link", "/tf"]),
        (
            ["--base-from", "tf", "--base-frame", "base_link"],  # named: the frames there
            ["--base-frame base_link: /tf has no transform to it", "perceptive/base_link, "],
        ),
        (["--base-frame", ""], ["--base-frame '': expected a frame name such as base_link"]),
    ],
)
def test_bad_options_are_one_line_and_nothing_written(simulated, tmp_path, args, fragments):
    proc = run_cli(
        "replay", simulated / "log.mcap", *args, "--out", tmp_path / "o", in_process=True
    )
    assert_one_line_error(proc, *fragments)
    assert not (tmp_path / "o").exists()


def _controllers(out: Path) -> dict[str, dict[str, object]]:
    return json.loads((out / "metrics.json").read_text())["controllers"]


def _replay_tf(log: Path, out: Path) -> dict[str, dict[str, object]]:
    """The metrics of the log replayed with the perceptive controller's base from /tf."""
    proc = run_cli(
        "replay", log, "--base-from", "tf", "--base-frame", "perceptive/base_link", "--out", out,
        in_process=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "note: base pose: perceptive/base_link in world from /tf" in proc.stdout
    return _controllers(out)


def test_base_from_tf_of_a_controllers_frame_measures_what_odometry_does(simulated, tmp_path):
    """coordtool's own /tf (world -> <controller>/base_link, at --tf-rate): the recorded
    entry from it against the one from the same run's odometry (every step). The log ends
    at the step the perceptive run came to rest: odometry's tail_s is that run's, /tf's
    20 Hz shows no rest before the end (null, docs/logs.md)."""
    log = simulated / "log.mcap"
    assert run_cli("replay", log, "--out", tmp_path / "odom", in_process=True).returncode == 0
    a, b = _controllers(tmp_path / "odom"), _replay_tf(log, tmp_path / "tf")
    assert a["perceptive"] == b["perceptive"]  # the controllers start from the same pose
    for key in ("pos_rms_m", "pos_max_m", "yaw_max_rad", "contour_max_m", "path_completed"):
        assert b["recorded"][key] == pytest.approx(a["recorded"][key], rel=1e-2), key
    run = _controllers(simulated)["perceptive"]["tail_s"]
    assert a["recorded"]["tail_s"] == pytest.approx(run, rel=1e-9)
    assert b["recorded"]["tail_s"] is None


def test_a_tail_from_tf_at_50_hz_is_odometrys(tmp_path):
    """The run of `simulated` logged with /tf at 50 Hz: the recorded entry from /tf sees
    the rest at the log's last step, as odometry does: the run's own tail_s."""
    out = tmp_path / "A"
    proc = run_cli(
        "simulate", "--scenario", "straight-line", "--duration", "2", *SETTINGS, "--tf-rate",
        "50", "--out", out, in_process=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    tail = _replay_tf(out / "log.mcap", tmp_path / "tf")["recorded"]["tail_s"]
    assert tail == pytest.approx(_controllers(out)["perceptive"]["tail_s"], rel=1e-9)


def test_a_third_party_tf_gives_the_base_of_the_frame_named(tmp_path):
    """turtlesim's /tf (example.bag: world -> turtle1, turtle2), replayed from its
    commands and the base of the frame named (its poses: tests/logs/test_logs_read.py); a
    frame it lacks is one line naming them."""
    bag, out = THIRD_PARTY / "example.bag", tmp_path / "new" / "out"
    head = ("replay", bag, "--twist-topic", "/turtle1/cmd_vel", "--base-frame")
    proc = run_cli(*head, "turtle3", "--out", out, in_process=True)
    assert_one_line_error(
        proc,
        f"{bag}: --base-frame turtle3: /tf has no transform to it",
        "expected one of its child frames: turtle1, turtle2",
    )
    assert list(tmp_path.iterdir()) == []
    proc = run_cli(*head, "turtle1", "--out", out, in_process=True)
    assert proc.returncode == 0, proc.stderr
    assert "note: base pose: turtle1 in world from /tf" in proc.stdout
    info = [
        " ".join(run_cli("info", bag, "--base-frame", f, in_process=True).stdout.split())
        for f in ("turtle1", "turtle3")
    ]  # info describes either: what replay would lack
    assert "base pose" not in info[0].split("missing for replay:", 1)[1]
    assert "no transform to turtle3 in /tf (its child frames: turtle1, turtle2)" in info[1]
    assert sorted(p.name for p in out.iterdir()) == [
        "log.mcap",
        "metrics.json",
        "timeseries.parquet",
    ]


def test_info_takes_a_joint_map_and_refuses_a_bad_one(simulated):
    log = str(simulated / "log.mcap")
    proc = run_cli(
        "info", log, "--joint-map", "x=arm_joint_1", "--joint-map", "y=arm_joint_1", in_process=True
    )
    assert_one_line_error(proc, "y=arm_joint_1: x is mapped to arm_joint_1 already")
    proc = run_cli("info", log, "--joint-map", "gripper=arm_joint_1", in_process=True)
    assert proc.returncode == 0, proc.stderr
    assert "joint map: /perceptive/joint_states never names gripper" in " ".join(
        proc.stdout.split()
    )


def test_the_recorded_entry_is_measured_like_the_controller_it_recorded(simulated, tmp_path):
    """A replay of a perceptive session: the recorded robot reads that run's errors."""
    ran = json.loads((simulated / "metrics.json").read_text())["controllers"]["perceptive"]
    out = tmp_path / "replayed"
    proc = run_cli("replay", str(simulated / "log.mcap"), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "metrics.json").read_text())
    recorded = doc["controllers"]["recorded"]
    assert recorded["reference"] == "r^d(t)"
    for key in ("contour_rms_m", "time_pos_rms_m", "time_pos_max_m"):
        assert recorded[key] == pytest.approx(ran[key], rel=0.05), key


def test_identify_on_a_log_whose_base_hardly_moves(tmp_path):
    """The operator lifts the tool: the base moves ~1 cm in 12 s, measured with 0.5 mm noise."""
    scenario = tmp_path / "lift.toml"
    scenario.write_text(
        'name = "lift"\nduration_s = 12.0\nseed = 3\n'
        '[commands]\nkind = "constant"\ntwist = [0.0, 0.0, 0.01, 0.0, 0.0, 0.0]\n'
        "[plant]\nbase_noise_m = 0.0005\nbase_noise_rad = 0.001\n"
    )
    run = tmp_path / "run"
    proc = run_cli("simulate", "--scenario", str(scenario), "--no-events", "--out", str(run))
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("replay", str(run / "log.mcap"), "--identify", "--out", str(tmp_path / "r"))
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())
    assert "identified block" not in text
    assert "identified tau_base_s: not identifiable from this log (the base hardly moved" in text
    assert "identified tau_arm_s = 0.02" in text and "95 % interval" in text
