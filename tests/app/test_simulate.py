"""`coordtool simulate`: output files, and one clear line for every kind of bad input."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from coordtool.core.metrics import METRIC_NAMES
from tests.support.cli import assert_one_line_error, run_cli

METRIC_KEYS = {*METRIC_NAMES, "reference"}  # the metrics and what the errors are measured against

POSE = ["x", "y", "z", "roll", "pitch", "yaw"]
TIMESERIES_COLUMNS = [
    "controller", "t", *POSE, *(f"{c}_d" for c in POSE),
    "e_pos", "e_yaw", "e_rot", "e_contour", "lag", "s_d", "s_star", "s_a", "s_b",
    "u_l", "u_r", *(f"u_{i}" for i in range(1, 8)),
    "base_x", "base_y", "base_theta", *(f"q_{i}" for i in range(1, 8)),
    "blocked_base", "blocked_arm",
]  # fmt: skip


@pytest.mark.slow
def test_simulate_writes_the_result_directory(tmp_path):
    out = tmp_path / "run"
    proc = run_cli(
        "simulate",
        "--scenario",
        "straight-line",
        "--duration",
        "3",
        "--block",
        "base:1-2",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "pos_rms_m" in proc.stdout and proc.stderr == ""
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["schema"] == "coordtool.metrics/1"
    assert doc["window_s"] == [0.0, 3.0]
    assert doc["events"] == [{"target": "base", "start": 1.0, "end": 2.0}]
    assert set(doc["controllers"]) == {"traditional", "perceptive"}
    for metrics in doc["controllers"].values():
        assert set(metrics) == METRIC_KEYS
    frame = pd.read_parquet(out / "timeseries.parquet")
    assert list(frame.columns) == TIMESERIES_COLUMNS  # the output contract, written out
    for name, rows in frame.groupby("controller"):
        assert len(rows) == doc["controllers"][name]["steps"]
    assert frame.loc[frame.t.between(1.0, 1.99), "blocked_base"].all()
    assert (out / "log.mcap").stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary left


@pytest.mark.slow
def test_simulate_is_reproducible_bit_for_bit(tmp_path):
    frames = []
    for name in ("a", "b"):
        proc = run_cli(
            "simulate",
            "--scenario",
            "spaceball",
            "--duration",
            "2",
            "--seed",
            "7",
            "--out",
            str(tmp_path / name),
        )
        assert proc.returncode == 0, proc.stderr
        frames.append(pd.read_parquet(tmp_path / name / "timeseries.parquet"))
    pd.testing.assert_frame_equal(frames[0], frames[1], check_exact=True)


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--block", "base:8-6"], ["base:8.0-6.0", "start < end"]),
        (["--block", "wheel:1-2"], ["wheel:1-2", "unknown target 'wheel'"]),
        (["--block", "base:one-2"], ["base:one-2", "numbers"]),
        (["--block", "base"], ["'base'", "TARGET:START-END"]),
        (["--rate", "0"], ["--rate 0.0", "positive"]),
        (["--rate", "-5"], ["--rate -5.0", "positive"]),
        (["--duration", "0"], ["--duration 0.0", "positive"]),
        (["--tf-rate", "0"], ["--tf-rate 0.0", "a positive number of Hz"]),
        (["--tf-rate", "-20"], ["--tf-rate -20.0", "a positive number of Hz"]),
        (["--tf-rate", "inf"], ["--tf-rate inf", "a positive number of Hz"]),
        (["--tf-rate", "nan"], ["--tf-rate nan", "a positive number of Hz"]),
        (["--tf-rate", "1e-300"], ["--tf-rate 1e-300", "a positive number of Hz, at least 1e-09"]),
        (["--tf-rate", "5e-324"], ["--tf-rate 5e-324", "at least 1e-09"]),
        (["--duration", "-1"], ["--duration -1.0", "positive"]),
        (["--scenario", "circle"], ["'circle'", "straight-line, spaceball"]),
        (["--robot", "/nonexistent/robot.toml"], ["/nonexistent/robot.toml", "no such file"]),
        (["--no-events", "--block", "base:1-2"], ["--no-events", "--block"]),
    ],
)
def test_bad_option_is_one_clear_line_and_no_output(tmp_path, args, fragments):
    out = tmp_path / "out"
    proc = run_cli("simulate", "--duration", "2", *args, "--out", str(out), in_process=True)
    assert_one_line_error(proc, *fragments)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("name = \n", ["scenario.toml", "not valid TOML"]),
        ('[commands]\nkind = "circle"\n', ["kind = 'circle'", "constant, spaceball"]),
        ('speed = 3\n[commands]\nkind = "constant"\n', ["unknown key 'speed'"]),
        ('[commands]\nkind = "constant"\ntwist = [1, 2]\n', ["twist", "list of 6"]),
        (
            '[commands]\nkind = "constant"\n[plant]\ntau_base_s = 3.0\n',
            ["tau_base_s = 3.0", "[0.3, 1.0]"],
        ),
        (
            '[commands]\nkind = "constant"\n[[events]]\ntarget = "base"\nstart = 5\nend = 4\n',
            ["start < end"],
        ),
        ('duration_s = "long"\n[commands]\nkind = "constant"\n', ["duration_s = 'long'"]),
    ],
)
def test_bad_scenario_file_is_one_clear_line(tmp_path, text, fragments):
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    out = tmp_path / "out"
    proc = run_cli("simulate", "--scenario", str(path), "--out", str(out), in_process=True)
    assert_one_line_error(proc, *fragments)
    assert not out.exists()


def test_bad_robot_file_is_one_clear_line(tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text(
        'urdf = "arm.urdf"\nee_frame = "tool"\nhome = [0]\n[base]\nwheel_radius_m = 0.2\n'
    )
    proc = run_cli("simulate", "--robot", robot, "--out", tmp_path / "out", in_process=True)
    assert_one_line_error(proc, "robot.toml", "does not exist")


def test_debug_shows_the_traceback(tmp_path):
    proc = run_cli("--debug", "simulate", "--rate", "0", "--out", str(tmp_path / "out"))
    assert proc.returncode == 1 and "Traceback" in proc.stderr


def test_scenario_and_run_size_are_named_by_flag_or_by_name(tmp_path):
    """The scenarios layer names its choices by their names (scenario, duration_s/rate_hz);
    simulate labels them with its flags: the user's lines are the flags'."""
    from coordtool.errors import BadConfigError
    from coordtool.scenarios import build_inputs, load_scenario
    from coordtool.settings.robot import load_robot

    with pytest.raises(BadConfigError, match=r"^scenario 'nope': no such file; built-in"):
        load_scenario("nope")
    scenario = load_scenario("straight-line")
    with pytest.raises(
        BadConfigError, match=r"^duration_s/rate_hz: 3600 s at 1000 Hz is 3\.6e\+06"
    ):
        build_inputs(scenario, load_robot(None), duration_s=3600.0, rate_hz=1000.0)
    out = tmp_path / "out"
    line = assert_one_line_error(
        run_cli("simulate", "--scenario", "nope", "--out", out, in_process=True)
    )
    assert (
        line
        == "error: --scenario 'nope': no such file; built-in scenarios are straight-line, spaceball"
    )
    line = assert_one_line_error(
        run_cli("simulate", "--duration", "3600", "--rate", "1000", "--out", out, in_process=True)
    )
    assert line == (
        "error: --duration/--rate: 3600 s at 1000 Hz is 3.6e+06 steps; expected at most 2e+06 "
        "(the outputs grow with every step): shorten it or lower the rate"
    )
    assert not out.exists()
