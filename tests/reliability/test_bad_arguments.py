"""Usage errors, bounds on flags, bad robot files and result files: one line, exit 1."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from coordtool.app.jobs import parse_block
from coordtool.core.commands import BlockTarget
from coordtool.core.run_limits import MAX_STEPS
from coordtool.errors import BadResultError
from coordtool.results.metrics_file import read_metrics
from coordtool.settings.robot import load_robot
from tests.support.cli import assert_one_line_error, run_cli

ROBOTS = Path(__file__).parents[2] / "coordtool" / "robots"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("simulate", "--seed", "abc", "--out", "o"), "'--seed'"),
        (("simulate", "--no-such-option", "--out", "o"), "--no-such-option"),
        (("simulate",), "'--out'"),
        (("info",), "'log'"),
        (("no-such-command",), "no-such-command"),
        (("report", "--html", "r.html"), "'dirs'"),
    ],
)
def test_a_usage_error_is_one_line_with_a_help_hint(
    tmp_path: Path, args: tuple[str, ...], fragment: str
) -> None:
    result = run_cli(*args, cwd=tmp_path)  # the console script: what a user sees
    line = assert_one_line_error(result, fragment, "--help")
    assert "coordtool" in line
    assert list(tmp_path.iterdir()) == []


def test_a_garbage_urdf_prints_only_the_error_line(tmp_path: Path) -> None:
    for name, text in (
        ("garbage.urdf", "garbage"),
        (
            "cycle.urdf",
            '<robot name="x"><link name="a"/><joint name="j" type="revolute">'
            '<parent link="a"/><child link="zz"/></joint></robot>',
        ),
    ):
        (tmp_path / name).write_text(text)
        toml = (ROBOTS / "msu.toml").read_text().replace("msu_arm.urdf", name)
        (tmp_path / "robot.toml").write_text(toml)
        result = run_cli("robot", "check", tmp_path / "robot.toml")  # C++ prints on fd 2
        assert_one_line_error(result, str(tmp_path / name), "not a valid URDF")


def test_block_times_are_numbers_with_exponents() -> None:
    event = parse_block("base:1e-3-2")
    assert (event.target, event.start_s, event.end_s) == (BlockTarget.BASE, 1e-3, 2.0)
    assert parse_block("arm:.5-1.5e1").end_s == 15.0


def test_block_that_is_no_numbers_is_one_line(tmp_path: Path) -> None:
    result = run_cli("simulate", "--block", "base:a-b", "--out", tmp_path / "o", in_process=True)
    assert_one_line_error(result, "--block 'base:a-b'", "numbers")


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--duration", "1e9"), "at most 3600"),
        (("--rate", "1e7"), "at most 10000"),
        (("--duration", "3600", "--rate", "1000"), f"at most {MAX_STEPS:g}"),
        (("--duration", "nan"), "--duration"),
        (("--rate", "-1"), "--rate"),
    ],
)
def test_run_size_is_bounded_before_any_work(
    tmp_path: Path, args: tuple[str, ...], fragment: str
) -> None:
    result = run_cli("simulate", *args, "--out", tmp_path / "o", in_process=True)
    assert_one_line_error(result, fragment)
    assert "outputs grow" in result.stderr or "positive" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_string_where_the_robot_toml_expects_a_number(tmp_path: Path) -> None:
    shutil.copy(ROBOTS / "msu_arm.urdf", tmp_path)
    toml = (ROBOTS / "msu.toml").read_text()
    for old, new, fragment in (
        ("wheel_radius_m = 0.2667", 'wheel_radius_m = "0.2667"', "wheel_radius_m"),
        ("xyz_m = [0.2, 0.0, 0.6]", 'xyz_m = ["a", 0.0, 0.6]', "xyz_m"),
        ("home = [0.0,", 'home = ["x",', "home"),
    ):
        (tmp_path / "robot.toml").write_text(toml.replace(old, new))
        result = run_cli("robot", "check", tmp_path / "robot.toml", in_process=True)
        assert_one_line_error(result, fragment)
    (tmp_path / "robot.toml").write_text(toml)
    assert load_robot(tmp_path / "robot.toml").n_joints == 7


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("res") / "run"
    assert run_cli("simulate", "--duration", "2", "--out", out).returncode == 0
    return out


def _with_metrics(folder: Path, src: Path, change) -> Path:
    shutil.copytree(src, folder)
    doc = json.loads((folder / "metrics.json").read_text())
    change(doc)
    text = json.dumps(doc) if not isinstance(doc, str) else doc
    (folder / "metrics.json").write_text(text)
    return folder


def test_an_empty_joint_limit_list_is_one_line(tmp_path: Path, result_dir: Path) -> None:
    run = _with_metrics(
        tmp_path / "run", result_dir, lambda d: d["robot"].update(joint_velocity_limit_rad_s=[])
    )
    with pytest.raises(BadResultError, match="joint_velocity_limit_rad_s"):
        read_metrics(run / "metrics.json")
    result = run_cli("report", run, "--html", tmp_path / "r.html", in_process=True)
    assert_one_line_error(result, "joint_velocity_limit_rad_s")
    assert not (tmp_path / "r.html").exists()


@pytest.mark.parametrize("depth", [20, 100_000])
def test_a_deeply_nested_metrics_file_is_one_line(
    tmp_path: Path, result_dir: Path, depth: int
) -> None:
    def nest(doc: dict) -> None:
        deep: dict = {}
        inner = deep
        for _ in range(min(depth, 50)):
            inner["k"] = {}
            inner = inner["k"]
        doc["plant"] = deep

    run = _with_metrics(tmp_path / "run", result_dir, nest)
    if depth > 50:  # deeper than json.dumps goes: write the text directly
        deep = '{"k": ' * depth + "1" + "}" * depth
        text = (run / "metrics.json").read_text()
        (run / "metrics.json").write_text(
            text.replace('"plant": {', f'"plant": {deep}, "x": {{', 1)
        )
    result = run_cli("report", run, "--html", tmp_path / "r.html", in_process=True)
    assert_one_line_error(result, str(run / "metrics.json"), "nested")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[commands]\nkind = {}\n", "kind = {}"),
        ('commands = "spaceball"\n', "expected a table [commands]"),
        ('duration_s = "15"\n[commands]\nkind = "spaceball"\n', "duration_s"),
        ('duration_s = 1e9\n[commands]\nkind = "spaceball"\n', "at most 3600"),
    ],
)
def test_a_scenario_toml_of_the_wrong_types_is_one_line(
    tmp_path: Path, text: str, fragment: str
) -> None:
    (tmp_path / "s.toml").write_text(f'name = "mine"\n{text}')
    result = run_cli(
        "simulate", "--scenario", tmp_path / "s.toml", "--out", tmp_path / "o", in_process=True
    )
    assert_one_line_error(result, str(tmp_path / "s.toml"), fragment)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["1e308", "Infinity", "NaN", "-1e300"])
def test_an_absurd_number_in_metrics_json_is_one_line(
    tmp_path: Path, result_dir: Path, value: str
) -> None:
    run = tmp_path / "run"
    shutil.copytree(result_dir, run)
    text = (run / "metrics.json").read_text()
    doc = json.loads(text)
    old = json.dumps(doc["robot"]["wheel_speed_limit_rad_s"])
    text = text.replace(f'"wheel_speed_limit_rad_s": {old}', f'"wheel_speed_limit_rad_s": {value}')
    (run / "metrics.json").write_text(text)
    result = run_cli("report", run, "--html", tmp_path / "r.html", in_process=True)
    assert_one_line_error(result, "wheel_speed_limit_rad_s", "finite number")
    assert not (tmp_path / "r.html").exists()


def test_absurd_commands_are_refused_before_the_closed_loop(tmp_path: Path) -> None:
    # a constant twist of 1e300 m/s crashed the interpreter inside the compiled loop
    (tmp_path / "s.toml").write_text(
        'name = "fast"\nduration_s = 2.0\n[commands]\nkind = "constant"\n'
        "twist = [1e300, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
    )
    result = run_cli("simulate", "--scenario", tmp_path / "s.toml", "--out", tmp_path / "o")
    assert_one_line_error(result, str(tmp_path / "s.toml"), "1e+300", "at most 1000")
    log = Path(__file__).parents[2] / "sample_logs" / "spaceball.mcap"
    result = run_cli("replay", log, "--scale", "1e300", "--out", tmp_path / "o", in_process=True)
    assert_one_line_error(result, "commands", "at most 1000")
    assert list(tmp_path.iterdir()) == [tmp_path / "s.toml"]
