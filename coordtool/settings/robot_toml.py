"""Writing a robot TOML: `coordtool robot init`'s commented file of what it found."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from coordtool.core.home import PostureCheck
from coordtool.core.kinematics import MobileManipulator

__all__ = ["render_robot_toml"]

_UNITS = {"revolute": ("rad", "rad/s"), "continuous": ("rad", "rad/s"), "prismatic": ("m", "m/s")}


def _num(value: float) -> str:
    """A number as TOML, short but exact to 1e-10."""
    text = f"{value + 0.0:.10g}"  # + 0.0: no "-0"
    return text if any(c in text for c in ".en") else text + ".0"


def _nums(values: Sequence[float] | np.ndarray) -> str:
    return "[" + ", ".join(_num(float(v)) for v in values) + "]"


def _string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def render_robot_toml(
    robot: MobileManipulator,
    urdf: str,
    given_locks: Sequence[tuple[str, float]],
    given_base: Sequence[str],
    home_check: PostureCheck,
) -> str:
    """The robot TOML of a robot built from a URDF, each value with where it came from.

    Args:
        robot: the robot, its home the picked one.
        urdf: the URDF's path as the file should name it.
        given_locks: the locks the user gave (other non-arm joints are locked by default).
        given_base: which of "wheel_radius_m", "track_width_m", "mount" the user gave.
        home_check: check_posture of the home.
    """
    config = robot.config
    lines = [
        f"# coordtool robot: {config.name}, written by `coordtool robot init` (docs/robots.md).",
        "# Values marked 'found' come from the URDF, 'given' from the command line; every",
        "# key can be edited or removed (removed: found again from the URDF when it can be).",
        f"name = {_string(config.name)}",
        f"urdf = {_string(urdf)}  # a relative path is relative to this file",
        f"ee_frame = {_string(config.ee_frame)}",
    ]
    if config.arm_root is not None:
        lines.append(f"arm_root = {_string(config.arm_root)}  # the link the arm starts at")
    lines.append("# arm joints, from the arm root to the end-effector:")
    for name, kind, lo, hi, v in zip(
        robot.joint_names,
        robot.joints.kinds,
        robot.q_min,
        robot.q_max,
        robot.qd_max,
        strict=True,
    ):
        unit, speed = _UNITS[kind]
        limits = "unbounded" if math.isinf(lo) else f"[{lo:.4g}, {hi:.4g}] {unit}"
        lines.append(f"#   {name}: {kind}, {limits}, {v:.4g} {speed}")
    T = home_check.T_base_ee
    finite = home_check.margins[np.isfinite(home_check.margins)]
    margin = f"{finite.min():.0%} of its range" if finite.size else "unbounded"
    lines += [
        f"# home: picked; manipulability {home_check.manipulability:.4g}, every joint at least "
        f"{margin}",
        f"# from its limits, end-effector {T[2, 3]:.3f} m above the ground and {T[0, 3]:.3f} m "
        "ahead of the base centre",
        f"home = {_nums(robot.home)}",
        f"wheel_joints = [{', '.join(_string(w) for w in robot.wheel_joint_names)}]",
    ]
    locked = dict(config.locked)
    if given_locks:
        lines += ["", "[locked]  # joints held still (given); others off the arm chain: zero or"]
        lines.append("# mid-range")
        lines += [f"{name} = {_num(value)}" for name, value in given_locks]
    others = [n for n in locked if n not in dict(given_locks) and n not in robot.wheel_joint_names]
    if others:
        lines.append(f"# also locked (zero or mid-range): {', '.join(others)}")
    base = config.base
    origin = {
        k: ("given" if k in given_base else "found")
        for k in ("wheel_radius_m", "track_width_m", "mount")
    }
    lines += [
        "",
        "[base]",
        f'model = {_string(base.model)}  # "differential" or "skid-steer" (loses turning rate)',
        f"wheel_radius_m = {_num(base.wheel_radius_m)}  # {origin['wheel_radius_m']}",
        f"track_width_m = {_num(base.track_width_m)}  # {origin['track_width_m']}",
    ]
    if base.wheelbase_m is not None:
        lines.append(f"wheelbase_m = {_num(base.wheelbase_m)}  # found (not used by the model)")
    lines += [
        f"wheel_speed_limit_rad_s = {_num(base.wheel_speed_limit_rad_s)}",
        "",
        f"[mount]  # {origin['mount']}: the arm root in the base frame (between the wheels,",
        "# on the ground, x forward, z up)",
        f"xyz_m = {_nums(config.mount.xyz_m)}",
        f"rpy_rad = {_nums(config.mount.rpy_rad)}",
    ]
    return "\n".join(lines) + "\n"
