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

# The Kinova j2s6s200 (three continuous joints) on a small differential base
KINOVA_TOML = f"""
urdf = "{KINOVA}"
ee_frame = "j2s6s200_end_effector"
home = [3.0, 3.0, 1.5, 7.0, 2.0, -4.0]
[base]
wheel_radius_m = 0.1
track_width_m = 0.5
[mount]
xyz_m = [0.2, 0.0, 0.4]
"""


def write_robot(tmp_path: Path, text: str, name: str = "robot.toml") -> Path:
    """A robot TOML in tmp_path."""
    path = tmp_path / name
    path.write_text(text)
    return path
