"""The robot TOML: a URDF, its end-effector frame, the base and the mount."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pinocchio as pin

from coordtool.core.kinematics import MobileManipulator
from coordtool.core.settings import BASE_MODELS, BaseSettings, MountSettings, RobotConfig
from coordtool.errors import BadConfigError
from coordtool.settings.tables import number_list, read_toml, settings_from_table

__all__ = ["DEFAULT_ROBOT_TOML", "ROBOTS_DIR", "load_robot", "load_robot_config"]

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
DEFAULT_ROBOT_TOML = ROBOTS_DIR / "msu.toml"


def load_robot(path: str | Path | None = None) -> MobileManipulator:
    """The robot of a TOML file, or the shipped "msu" robot when ``path`` is None.

    Raises:
        BadConfigError: naming the file and key at fault, or the URDF that does not parse.
    """
    config = load_robot_config(None if path is None else Path(path))
    try:
        urdf_text = config.urdf_path.read_text()
        model = pin.buildModelFromXML(urdf_text)
    except (OSError, UnicodeDecodeError) as err:
        raise BadConfigError(f"{config.urdf_path}: cannot read the URDF ({err})") from err
    except (RuntimeError, ValueError) as err:
        raise BadConfigError(f"{config.urdf_path}: not a valid URDF ({err})") from err
    return MobileManipulator(config, model, urdf_text)


def load_robot_config(path: Path | None = None) -> RobotConfig:
    """Read and validate a robot TOML (the shipped "msu" robot when ``path`` is None).

    Raises:
        BadConfigError: naming the file and key at fault.
    """
    path = DEFAULT_ROBOT_TOML if path is None else Path(path)
    data = read_toml(path)
    allowed = {"name", "urdf", "ee_frame", "home", "wheel_joints", "base", "mount", "joint_map"}
    for key in data:
        if key not in allowed:
            raise BadConfigError(
                f"{path}: unknown key {key!r}; expected one of {', '.join(sorted(allowed))}"
            )
    for key in ("urdf", "ee_frame", "home", "base"):
        if key not in data:
            raise BadConfigError(f"{path}: missing key {key!r}")
    if not isinstance(data["urdf"], str) or not isinstance(data["ee_frame"], str):
        raise BadConfigError(f"{path}: 'urdf' and 'ee_frame' must be strings")
    urdf_path = Path(data["urdf"])
    if not urdf_path.is_absolute():
        urdf_path = (path.parent / urdf_path).resolve()
    if not urdf_path.is_file():
        raise BadConfigError(f"{path}: urdf {str(urdf_path)!r} does not exist")
    base_table = data["base"]
    if not isinstance(base_table, Mapping):
        raise BadConfigError(f"{path} [base]: expected a table")
    for key in ("wheel_radius_m", "track_width_m", "wheelbase_m"):
        if key not in base_table:
            raise BadConfigError(f"{path} [base]: missing key {key!r}")
    base = settings_from_table(BaseSettings, base_table, f"{path} [base]")
    for name in ("wheel_radius_m", "track_width_m", "wheelbase_m", "wheel_speed_limit_rad_s"):
        value = getattr(base, name)
        if not value > 0:
            raise BadConfigError(f"{path} [base] {name} = {value}: expected a positive number")
    if base.model not in BASE_MODELS:
        raise BadConfigError(
            f"{path} [base] model = {base.model!r}: expected one of {', '.join(BASE_MODELS)}"
        )
    mount = settings_from_table(MountSettings, data.get("mount", {}), f"{path} [mount]")
    wheel_joints = data.get("wheel_joints", ["left_wheel_joint", "right_wheel_joint"])
    if (
        not isinstance(wheel_joints, list)
        or len(wheel_joints) != 2
        or not all(isinstance(w, str) for w in wheel_joints)
    ):
        raise BadConfigError(f"{path}: wheel_joints = {wheel_joints!r}: expected two names")
    joint_map = _joint_map(data.get("joint_map", {}), path)
    return RobotConfig(
        name=str(data.get("name", path.stem)),
        urdf_path=urdf_path,
        ee_frame=data["ee_frame"],
        home=number_list(data["home"], None, f"{path} home"),
        base=base,
        mount=mount,
        wheel_joints=(wheel_joints[0], wheel_joints[1]),
        source=path,
        joint_map=joint_map,
    )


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
