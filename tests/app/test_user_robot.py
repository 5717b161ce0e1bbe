"""A user's robot that is not the default: a six-joint arm goes through simulate, replay, report."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.support.cli import run_cli

pytestmark = pytest.mark.slow  # simulate, replay and report of another robot

ROBOTS = Path(__file__).parents[2] / "coordtool" / "robots"


def _six_joint_robot(tmp_path: Path) -> Path:
    urdf = (ROBOTS / "msu_arm.urdf").read_text()
    start, end = urdf.index('  <joint name="arm_joint_7"'), urdf.index('  <joint name="ee_joint"')
    urdf = urdf[:start] + urdf[end:]
    urdf = urdf.replace('<parent link="arm_link_7"/>', '<parent link="arm_link_6"/>')
    urdf = re.sub(r'  <link name="arm_link_7">.*?</link>\n', "", urdf, flags=re.S)
    (tmp_path / "arm6.urdf").write_text(urdf)
    toml = (ROBOTS / "msu.toml").read_text()
    toml = toml.replace('urdf = "msu_arm.urdf"', 'urdf = "arm6.urdf"')
    toml = toml.replace(
        "home = [0.0, -1.0, 0.0, -1.3, 0.0, -1.0, 0.0]", "home = [0.0, -1.0, 0.0, -1.3, 0.0, -1.0]"
    )
    path = tmp_path / "six.toml"
    path.write_text(toml)
    return path


def test_six_joint_robot_end_to_end(tmp_path):
    robot = _six_joint_robot(tmp_path)
    sim = tmp_path / "sim"
    proc = run_cli("simulate", "--robot", str(robot), "--duration", "2", "--out", str(sim))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((sim / "metrics.json").read_text())
    assert len(doc["robot"]["joint_velocity_limit_rad_s"]) == 6
    assert doc["controllers"]["perceptive"]["pos_max_m"] < 0.01
    proc = run_cli(
        "replay", str(sim / "log.mcap"), "--robot", str(robot), "--out", str(tmp_path / "rep")
    )
    assert proc.returncode == 0, proc.stderr
    html = tmp_path / "page.html"
    proc = run_cli("report", str(sim), str(tmp_path / "rep"), "--html", str(html))
    assert proc.returncode == 0, proc.stderr
    assert html.stat().st_size > 0
