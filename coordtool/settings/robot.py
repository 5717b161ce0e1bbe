"""The robot TOML: a URDF, its end-effector frame and arm chain, the base and the mount."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from coordtool.core.joints import ArmJoints
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.settings import (
    BASE_MODELS,
    BaseSettings,
    JointLimit,
    MountSettings,
    RobotConfig,
)
from coordtool.errors import BadConfigError
from coordtool.settings.tables import number_list, read_toml, settings_from_table
from coordtool.settings.urdf import (
    ReducedArm,
    UrdfRobot,
    WheelGroups,
    find_wheels,
    parse_urdf,
    reduce_arm,
)

__all__ = [
    "DEFAULT_ROBOT_TOML",
    "ROBOTS_DIR",
    "load_robot",
    "load_robot_config",
    "mount_of",
    "robot_from_data",
]

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
DEFAULT_ROBOT_TOML = ROBOTS_DIR / "msu.toml"
DEFAULT_WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")
_KEYS = (
    "name",
    "urdf",
    "ee_frame",
    "arm_root",
    "home",
    "wheel_joints",
    "locked",
    "joints",
    "base",
    "mount",
    "joint_map",
)
_JOINT_KEYS = ("lower", "upper", "velocity")


def load_robot(path: str | Path | None = None) -> MobileManipulator:
    """The robot of a TOML file, or the shipped "msu" robot when ``path`` is None.

    Raises:
        BadConfigError: naming the file and key (or joint) at fault, or the URDF that
            does not parse.
    """
    path = DEFAULT_ROBOT_TOML if path is None else Path(path)
    config, arm, text = _from_data(read_toml(path), path, path.parent)
    return MobileManipulator(config, arm.model, text)


def robot_from_data(data: Mapping[str, Any], source: Path) -> MobileManipulator:
    """The robot of a robot TOML's content, before any file holds it (`robot init`).

    Without ``home`` the arm starts at the middle of its limits (zero for unbounded joints).

    Args:
        data: the TOML's tables; its ``urdf`` an absolute path.
        source: how to name the robot in errors.

    Raises:
        BadConfigError: as load_robot.
    """
    config, arm, text = _from_data({"home": [], **data}, source, source.parent)
    if "home" not in data:
        joints = ArmJoints.of_model(arm.model, config.joint_limits, str(source))
        bounded = np.isfinite(joints.q_max - joints.q_min)
        # continuous joints (+-inf limits) start at 0, with no inf - inf computed for them
        mid = np.zeros(bounded.size)
        mid[bounded] = 0.5 * (joints.q_min[bounded] + joints.q_max[bounded])
        config = replace(config, home=tuple(float(v) for v in mid))
    return MobileManipulator(config, arm.model, text)


def load_robot_config(path: Path | None = None) -> RobotConfig:
    """Read and validate a robot TOML (the shipped "msu" robot when ``path`` is None).

    What the TOML leaves out is taken from the URDF: wheel joints, radius and track, the
    wheel speed limit and the mount (see docs/robots.md).

    Raises:
        BadConfigError: naming the file and key at fault.
    """
    path = DEFAULT_ROBOT_TOML if path is None else Path(path)
    return _from_data(read_toml(path), path, path.parent)[0]


def _read_urdf(path: Path, urdf_path: Path) -> tuple[UrdfRobot, str]:
    try:
        text = urdf_path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise BadConfigError(f"{path}: urdf {str(urdf_path)!r}: cannot read ({err})") from err
    return parse_urdf(text, str(urdf_path)), text


def _from_data(
    data: Mapping[str, Any], path: Path, base_dir: Path
) -> tuple[RobotConfig, ReducedArm, str]:
    for key in data:
        if key not in _KEYS:
            raise BadConfigError(
                f"{path}: unknown key {key!r}; expected one of {', '.join(sorted(_KEYS))}"
            )
    for key in ("urdf", "ee_frame", "home"):
        if key not in data:
            raise BadConfigError(f"{path}: missing key {key!r}")
    for key in ("urdf", "ee_frame", "arm_root", "name"):
        if key in data and not isinstance(data[key], str):
            raise BadConfigError(f"{path}: {key} = {data[key]!r}: expected a string")
    urdf_path = Path(data["urdf"])
    try:
        if not urdf_path.is_absolute():
            urdf_path = (base_dir / urdf_path).resolve()
        found = urdf_path.is_file()
    except (OSError, RuntimeError) as err:  # a name too long, a loop of links
        raise BadConfigError(f"{path}: urdf {data['urdf'][:80]!r}: cannot be used ({err})") from err
    if not found:
        raise BadConfigError(f"{path}: urdf {str(urdf_path)!r} does not exist")
    urdf, text = _read_urdf(path, urdf_path)
    locked = _locked(path, data.get("locked", {}))
    arm = reduce_arm(urdf, data["ee_frame"], data.get("arm_root"), dict(locked), str(path))
    wheels = _wheels(path, data, urdf)
    base = _base(path, data.get("base", {}), wheels)
    mount = _mount(path, data, arm, wheels, base)
    return (
        RobotConfig(
            name=str(data.get("name", path.stem)),
            urdf_path=urdf_path,
            ee_frame=data["ee_frame"],
            home=number_list(data["home"], None, f"{path} home"),
            base=base,
            mount=mount,
            wheel_joints=DEFAULT_WHEEL_JOINTS if wheels is None else wheels[0],
            source=path,
            arm_root=data.get("arm_root"),
            locked=arm.locked,
            joint_limits=_joint_limits(path, data.get("joints", {})),
            joint_map=_joint_map(data.get("joint_map", {}), path),
        ),
        arm,
        text,
    )


def _wheels(
    path: Path, data: Mapping[str, Any], urdf: UrdfRobot
) -> tuple[tuple[str, str], WheelGroups | None] | None:
    """(left and right joint names for the log, the URDF's wheels if it has them)."""
    names = data.get("wheel_joints")
    if names is not None and (
        not isinstance(names, list)
        or len(names) not in (2, 4)
        or not all(isinstance(w, str) for w in names)
    ):
        raise BadConfigError(f"{path}: wheel_joints = {names!r}: expected 2 or 4 joint names")
    in_urdf = None if names is None else [n for n in names if urdf.model.existJointName(n)]
    if names is not None and not in_urdf:  # names for the log of a URDF without wheels
        return (names[0], names[-1]), None
    groups = find_wheels(urdf, None if names is None else tuple(names), str(path))
    if groups is None:
        return None
    return (groups.left[0], groups.right[0]), groups


def _base(
    path: Path, table: Any, wheels: tuple[tuple[str, str], WheelGroups | None] | None
) -> BaseSettings:
    where = f"{path} [base]"
    if not isinstance(table, Mapping):
        raise BadConfigError(f"{where}: expected a table")
    groups = None if wheels is None else wheels[1]
    found = {}
    if groups is not None:
        found = {
            "wheel_radius_m": groups.radius_m,
            "track_width_m": groups.track_width_m,
            "wheelbase_m": groups.wheelbase_m,
            "wheel_speed_limit_rad_s": groups.speed_limit_rad_s,
        }
    values = {k: v for k, v in found.items() if v is not None}
    values.update(table)
    for key in ("wheel_radius_m", "track_width_m"):
        if key not in values:
            reason = (
                "the URDF has no wheel joints to take it from"
                if groups is None
                else "the wheels' collision geometry is not a cylinder or sphere"
            )
            raise BadConfigError(f"{where}: missing key {key!r} ({reason})")
    base = settings_from_table(BaseSettings, values, where)
    if base.model not in BASE_MODELS:
        raise BadConfigError(
            f"{where} model = {base.model!r}: expected one of {', '.join(BASE_MODELS)}"
        )
    for name in ("wheel_radius_m", "track_width_m", "wheelbase_m", "wheel_speed_limit_rad_s"):
        value = getattr(base, name)
        if value is not None and not (isinstance(value, float) and value > 0):
            raise BadConfigError(f"{where} {name} = {value!r}: expected a positive number")
    return base


def mount_of(T_base_arm: np.ndarray) -> MountSettings:
    """The [mount] of a (4, 4) pose of the arm root in the base frame."""
    xyz = tuple(float(v) for v in T_base_arm[:3, 3])
    rpy = tuple(float(v) for v in pin.rpy.matrixToRpy(T_base_arm[:3, :3]))
    return MountSettings(xyz_m=xyz, rpy_rad=rpy)  # type: ignore[arg-type]


def _mount(
    path: Path,
    data: Mapping[str, Any],
    arm: ReducedArm,
    wheels: tuple[tuple[str, str], WheelGroups | None] | None,
    base: BaseSettings,
) -> MountSettings:
    """The TOML's [mount], else the arm root in the base frame by the URDF's transforms."""
    groups = None if wheels is None else wheels[1]
    if "mount" in data or groups is None:
        return settings_from_table(MountSettings, data.get("mount", {}), f"{path} [mount]")
    T_root_base = np.eye(4)
    x, y, z = groups.centre_m
    T_root_base[:3, 3] = (x, y, z - base.wheel_radius_m)
    return mount_of(np.linalg.inv(T_root_base) @ arm.T_root_arm)


def _locked(path: Path, table: Any) -> tuple[tuple[str, float], ...]:
    if not isinstance(table, Mapping):
        raise BadConfigError(f"{path} [locked]: expected a table of joint = value")
    out = []
    for name, value in table.items():
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise BadConfigError(f"{path} [locked] {name} = {value!r}: expected a number")
        out.append((str(name), float(value)))
    return tuple(out)


def _joint_limits(path: Path, table: Any) -> tuple[JointLimit, ...]:
    if not isinstance(table, Mapping):
        raise BadConfigError(f"{path} [joints]: expected tables [joints.NAME]")
    out = []
    for name, limits in table.items():
        where = f"{path} [joints.{name}]"
        if not isinstance(limits, Mapping):
            raise BadConfigError(f"{where}: expected a table of {', '.join(_JOINT_KEYS)}")
        for key, value in limits.items():
            if key not in _JOINT_KEYS:
                raise BadConfigError(
                    f"{where}: unknown key {key!r}; expected one of {', '.join(_JOINT_KEYS)}"
                )
            if isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
                raise BadConfigError(f"{where} {key} = {value!r}: expected a number")
        out.append(JointLimit(str(name), *(_float(limits.get(k)) for k in _JOINT_KEYS)))
    return tuple(out)


def _float(value: Any) -> float | None:
    return None if value is None else float(value)


def _joint_map(table: object, path: Path) -> tuple[tuple[str, str], ...]:
    """The [joint_map] table: log joint name = URDF joint name, both strings."""
    if not isinstance(table, Mapping):
        raise BadConfigError(f"{path} [joint_map]: expected a table of log name = URDF name")
    out = []
    for log_name, urdf_name in table.items():
        if not isinstance(urdf_name, str) or not urdf_name:
            raise BadConfigError(
                f"{path} [joint_map] {log_name!r} = {urdf_name!r}: expected a URDF joint name"
            )
        out.append((str(log_name), urdf_name))
    return tuple(out)
