"""The vendor URDFs of the example-robot-data package (a test dependency; not copied here)."""

from __future__ import annotations

import sysconfig
from pathlib import Path

ROBOT_DATA = (
    Path(sysconfig.get_paths()["purelib"])
    / "cmeel.prefix"
    / "share"
    / "example-robot-data"
    / "robots"
)
TIAGO = ROBOT_DATA / "tiago_description" / "robots" / "tiago_no_hand.urdf"
UR5 = ROBOT_DATA / "ur_description" / "urdf" / "ur5_robot.urdf"
PANDA = ROBOT_DATA / "panda_description" / "urdf" / "panda.urdf"
KINOVA = ROBOT_DATA / "kinova_description" / "robots" / "kinova.urdf"


def write_robot(tmp_path: Path, text: str, name: str = "robot.toml") -> Path:
    """A robot TOML in tmp_path."""
    path = tmp_path / name
    path.write_text(text)
    return path
