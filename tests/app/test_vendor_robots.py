"""Three vendor robots end to end: robot init -> robot check -> simulate both scenarios -> report.

TIAGo (PAL) with its torso locked, a UR5 and a Panda each on a differential base, from the
example-robot-data package (a test dependency).
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coordtool.results.directory import run
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot
from tests.support.cli import run_cli
from tests.support.kinematics import fd_jacobian, pinv_command
from tests.support.vendor import PANDA, TIAGO, UR5

pytestmark = pytest.mark.slow

ARM_ON_A_CART = ["--wheel-radius", "0.1", "--track-width", "0.5", "--mount", "0.2,0,0.4"]
ROBOTS = {
    "tiago": (TIAGO, ["--ee", "arm_tool_link", "--arm-root", "torso_lift_link",
                      "--lock", "torso_lift_joint=0.15"]),
    "ur5": (UR5, ["--ee", "tool0", *ARM_ON_A_CART]),
    "panda": (PANDA, ["--ee", "panda_hand", "--lock", "panda_finger_joint1=0.02",
                      "--lock", "panda_finger_joint2=0.02", *ARM_ON_A_CART]),
}  # fmt: skip
SCENARIOS = ("straight-line", "spaceball")


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def made(request, tmp_path_factory) -> tuple[str, Path]:
    """The robot TOML written by `coordtool robot init`."""
    name = request.param
    urdf, flags = ROBOTS[name]
    out = tmp_path_factory.mktemp(name) / f"{name}.toml"
    proc = run_cli("robot", "init", str(urdf), *flags, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return name, out


def test_init_check_simulate_report(made, tmp_path):
    name, toml = made
    doc = tomllib.loads(toml.read_text())
    assert doc["base"]["model"] == "differential"
    check = run_cli("robot", "check", str(toml))
    assert check.returncode == 0, check.stdout + check.stderr
    assert "manipulability" in check.stdout
    robot = load_robot(toml)
    dirs = []
    for scenario in SCENARIOS:
        out = tmp_path / scenario
        proc = run_cli("simulate", "--robot", str(toml), "--scenario", scenario, "--out", str(out))
        assert proc.returncode == 0, proc.stderr
        metrics = json.loads((out / "metrics.json").read_text())["controllers"]
        for controller, m in metrics.items():
            assert m["path_completed"] >= 0.99, (name, scenario, controller, m)
            assert m["limit_time_s"] == 0.0, (name, scenario, controller, m)
            assert m["manipulability_min"] > 0.0
        frame = pd.read_parquet(out / "timeseries.parquet")
        q = frame[[f"q_{i + 1}" for i in range(robot.n_joints)]].to_numpy()
        assert (q >= robot.q_min - 1e-12).all() and (q <= robot.q_max + 1e-12).all()
        dirs.append(str(out))
    proc = run_cli("report", *dirs, "--html", str(tmp_path / "report.html"))
    assert proc.returncode == 0, proc.stderr


def test_ideal_plant_controllers_agree(made):
    """Claim 1 on a vendor robot: without plant errors both controllers track alike."""
    _, toml = made
    robot = load_robot(toml)
    for name in SCENARIOS:
        scenario = load_scenario(name)
        result = run(robot, scenario.plant.as_ideal(), scenario.controller,
                     build_inputs(scenario, robot, events=()))  # fmt: skip
        trad, perc = (result.metrics[c] for c in ("traditional", "perceptive"))
        assert perc.pos_rms_m == pytest.approx(trad.pos_rms_m, rel=0.01), name


def test_whole_body_jacobian_against_finite_differences(made):
    """The kernel's J_m (through the undamped command, J_m^+ twist) against FK differences."""
    _, toml = made
    robot = load_robot(toml)
    rng = np.random.default_rng(5)
    for _ in range(10):
        base = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi)])
        q = robot.home + rng.uniform(-0.3, 0.3, robot.n_joints)
        q = np.clip(q, robot.q_min, robot.q_max)
        twist = rng.normal(size=6)
        expected = np.linalg.pinv(fd_jacobian(robot, base, q)) @ twist
        got = pinv_command(robot, base, q, twist)
        assert np.linalg.norm(got - expected) <= 1e-5 * max(np.linalg.norm(expected), 1e-3)
