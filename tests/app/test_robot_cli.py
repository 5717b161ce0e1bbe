"""`coordtool robot init` and `robot check`: bad flags and robots are one clear line, exit 1."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from coordtool.core.home import check_posture, limit_margins
from coordtool.settings.robot import load_robot
from tests.support.cli import assert_one_line_error, run_cli
from tests.support.vendor import TIAGO, UR5

CART = ["--wheel-radius", "0.1", "--track-width", "0.5", "--mount", "0.2,0,0.4"]


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        ([str(UR5), "--ee", "tool0"], ["no wheel joints", "give --wheel-radius, --track-width"]),
        ([str(UR5), "--ee", "tool0", "--wheel-radius", "0.1", "--track-width", "0.5"], ["--mount"]),
        ([str(UR5), "--ee", "tool9", *CART], ["ee_frame 'tool9' is not a frame of"]),
        ([str(UR5), "--ee", "tool0", "--lock", "elbow_joint", *CART], ["--lock 'elbow_joint'"]),
        ([str(UR5), "--ee", "tool0", "--lock", "elbow=1", *CART], ["'elbow' is not a movable"]),
        ([str(UR5), "--ee", "tool0", *CART[:4], "--mount", "1,2"], ["--mount '1,2': expected"]),
        ([str(UR5), "--ee", "tool0", "--wheel-radius", "-1", *CART[2:]], ["--wheel-radius -1.0"]),
        ([str(UR5), "--ee", "tool0", "--base-model", "tank", *CART], ["model = 'tank'"]),
        (["nowhere.urdf", "--ee", "tool0", *CART], ["nowhere.urdf: no such URDF file"]),
        ([str(TIAGO), "--ee", "arm_tool_link", "--arm-root", "head_2_link"], ["'head_2_link'"]),
    ],
)  # fmt: skip
def test_bad_init_is_one_line_and_writes_nothing(tmp_path, args, fragments):
    out = tmp_path / "robot.toml"
    proc = run_cli("robot", "init", *args, "--out", str(out))
    assert_one_line_error(proc, *fragments)
    assert list(tmp_path.iterdir()) == []


def test_init_out_is_a_file_its_folders_made(tmp_path):
    proc = run_cli("robot", "init", str(UR5), "--ee", "tool0", *CART, "--out", str(tmp_path))
    assert_one_line_error(proc, f"--out {tmp_path}: is a folder")
    missing = tmp_path / "no" / "r.toml"
    proc = run_cli("robot", "init", str(UR5), "--ee", "tool0", *CART, "--out", str(missing))
    assert proc.returncode == 0, proc.stderr
    assert load_robot(missing).n_joints == 6


def test_init_writes_what_it_found_and_given(tmp_path):
    out = tmp_path / "ur5.toml"
    proc = run_cli("robot", "init", str(UR5), "--ee", "tool0", *CART, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    doc = tomllib.loads(out.read_text())
    assert doc["base"] == {
        "model": "differential",
        "wheel_radius_m": 0.1,
        "track_width_m": 0.5,
        "wheel_speed_limit_rad_s": 8.0,
    }
    assert doc["mount"] == {"xyz_m": [0.2, 0.0, 0.4], "rpy_rad": [0.0, 0.0, 0.0]}
    robot = load_robot(out)
    check = check_posture(robot, robot.home)
    assert check.problems == ()
    # the picked home: away from the limits, the end-effector high and ahead
    assert limit_margins(robot, robot.home).min() >= 0.15 - 1e-9
    assert check.T_base_ee[2, 3] >= 0.2 and check.T_base_ee[0, 3] >= 0.3
    assert check.sigma_min > 0.05


def _with_home(tmp_path, home):
    out = tmp_path / "ur5.toml"
    run_cli("robot", "init", str(UR5), "--ee", "tool0", *CART, "--out", str(out))
    doc = out.read_text()
    start = doc.index("home = [")
    end = doc.index("]", start)
    out.write_text(doc[:start] + f"home = {home}" + doc[end + 1 :])
    return out


def test_check_names_each_problem(tmp_path):
    # shoulder_lift at 6.2 of [-2 pi, 2 pi]: 0.6 % of its range from the limit; the elbow
    # straight with the arm pointing down: the end-effector below the ground, singular
    path = _with_home(tmp_path, [0.0, 6.2, 0.0, 0.0, 0.0, 0.0])
    proc = run_cli("robot", "check", str(path))
    assert proc.returncode == 1
    # (2 pi - 6.2) / 4 pi of the range from the limit
    assert "home 6.2 (0.7% of its range from a limit)" in proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert all(line.startswith(f"error: {path}: home ") for line in lines), lines
    assert any("shoulder_lift_joint = 6.2 is within 5% of a limit" in line for line in lines)
    robot = load_robot(path)
    T = check_posture(robot, robot.home).T_base_ee
    below = T[2, 3] < 0
    assert any("below the ground" in line for line in lines) == below
    assert "Traceback" not in proc.stderr


def test_check_of_a_singular_home(tmp_path):
    path = _with_home(tmp_path, [0.0, -1.5707963, 0.0, -1.5707963, 0.0, 0.0])
    robot = load_robot(path)
    sigma = np.linalg.svd(robot.arm(robot.home).J_a, compute_uv=False)
    assert sigma[-1] < 1e-3  # independent: the straight-up UR5 is singular
    proc = run_cli("robot", "check", str(path))
    assert proc.returncode == 1
    assert "home is singular" in proc.stderr


def test_check_of_an_unknown_frame_is_one_line(tmp_path):
    path = _with_home(tmp_path, [0.0, -1.0, 1.0, 0.0, 1.0, 0.0])
    path.write_text(path.read_text().replace('ee_frame = "tool0"', 'ee_frame = "tool9"'))
    assert_one_line_error(run_cli("robot", "check", str(path)), "ee_frame 'tool9' is not a frame")
