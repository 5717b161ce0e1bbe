"""Typed, validated settings (robot, plant, controllers) read from TOML at the edge."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields, replace
from pathlib import Path
from typing import Any, Literal, TypeVar

from coordtool.errors import BadConfigError

__all__ = [
    "BaseSettings",
    "ControllerSettings",
    "MountSettings",
    "PlantSettings",
    "RobotConfig",
    "load_robot_config",
    "number_list",
    "read_toml",
    "settings_from_table",
]

ArmReference = Literal["plan", "world"]
ROBOTS_DIR = Path(__file__).parent / "robots"
DEFAULT_ROBOT_TOML = ROBOTS_DIR / "msu.toml"


@dataclass(frozen=True, slots=True)
class BaseSettings:
    """Skid-steer base geometry; both wheels of a side share one speed (eq. 9)."""

    wheel_radius_m: float
    track_width_m: float
    wheelbase_m: float
    wheel_speed_limit_rad_s: float = 8.0


@dataclass(frozen=True, slots=True)
class MountSettings:
    """Pose of the arm's mounting flange in the base frame."""

    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """A mobile manipulator: arm URDF, end-effector frame, base and mount numbers."""

    name: str
    urdf_path: Path
    ee_frame: str
    home: tuple[float, ...]
    base: BaseSettings
    mount: MountSettings
    wheel_joints: tuple[str, str] = ("left_wheel_joint", "right_wheel_joint")
    source: Path | None = None


@dataclass(frozen=True, slots=True)
class PlantSettings:
    """The simulated robot: a slow, error-prone base and a fast, precise arm (Sec. IV).

    Attributes:
        tau_base_s: first-order lag of the wheel speeds (allowed 0.3-1.0 s).
        turning_efficiency: realised / commanded turning rate of the skid-steer base,
            i.e. nominal track / effective track (allowed 0.7-0.95).
        slip_v_std: relative standard deviation of the realised forward speed per step.
        slip_omega_std: relative standard deviation of the realised turning rate per step.
        tau_arm_s: first-order lag of the joint velocities (allowed 0.01-0.05 s).
        base_noise_m, base_noise_rad, joint_noise_rad: measurement noise (std).
        substeps: integration sub-steps per control step for the base.
        ideal: no lag, slip, noise (and no events, set by the caller).
    """

    tau_base_s: float = 0.5
    turning_efficiency: float = 0.8
    slip_v_std: float = 0.02
    slip_omega_std: float = 0.05
    tau_arm_s: float = 0.02
    base_noise_m: float = 0.0
    base_noise_rad: float = 0.0
    joint_noise_rad: float = 0.0
    substeps: int = 8
    ideal: bool = False

    def __post_init__(self) -> None:
        if not self.ideal:
            _check_range("plant.tau_base_s", self.tau_base_s, 0.3, 1.0)
            _check_range("plant.turning_efficiency", self.turning_efficiency, 0.7, 0.95)
            _check_range("plant.tau_arm_s", self.tau_arm_s, 0.01, 0.05)
        for name in (
            "slip_v_std",
            "slip_omega_std",
            "base_noise_m",
            "base_noise_rad",
            "joint_noise_rad",
        ):
            _check_range(f"plant.{name}", getattr(self, name), 0.0, 1.0)
        if self.substeps < 1:
            raise BadConfigError(f"plant.substeps = {self.substeps}: expected an integer >= 1")

    @property
    def measurement_noisy(self) -> bool:
        """Whether measured outputs differ from the true state."""
        return not self.ideal and bool(
            self.base_noise_m or self.base_noise_rad or self.joint_noise_rad
        )

    def as_ideal(self) -> PlantSettings:
        """The same plant with no lag, slip, noise or turning error."""
        return replace(self, ideal=True)


@dataclass(frozen=True, slots=True)
class ControllerSettings:
    """Gains shared by both controllers (same order on purpose: a fair comparison).

    Attributes:
        k_r: task-space gain K_r of eq. 12 [1/s] (traditional and the plan's nominal loop).
        k_b: base gain of eq. 16 [1/s].
        k_a: arm gain of eq. 16 [1/s].
        k_null: gain on the manipulability gradient in the null space (eq. 11's u0).
        k_posture: perceptive arm's null-space gain towards the plan's joints q^d(s*)
            [1/s]; without it the arm's redundancy drifts from the plan's until a joint
            stops at a limit the plan avoids, and s_a (so s*) stops for good.
        damping: damping of the pseudo-inverse (0 = plain Moore-Penrose).
        rho_m: length that weighs rotation in the generalised arc length and projections.
        w_base: weights W_b of eq. 15 on (travelled distance [m], heading [rad]).
        w_arm_pos, w_arm_rot: weights W_a of eq. 15 on the arm's position and rotation.
        window_back, window_ahead: plan segments searched around the previous s (eq. 15);
            few behind, so a projection cannot fall back across a fold of the plan.
        arm_reference: "plan" (default, eq. 16 as printed) tracks the arm's planned pose
            r_a^d(s*) in the arm base frame, which passes every base error on to the
            end-effector; "world" tracks the desired end-effector pose at s* seen from the
            measured base, so the fast arm also corrects the slow base (about half the
            spaceball error) but, on an ideal robot, is no longer identical in time to the
            traditional controller (docs/results-notes.md).
        lead_tol_m: how far ahead of s* a subsystem must be to count as the faster one,
            whose feed-forward is slowed to the pace of s* (eq. 16, see PerceptiveController).
    """

    k_r: float = 5.0
    k_b: float = 5.0
    k_a: float = 5.0
    k_null: float = 1.0
    k_posture: float = 5.0
    damping: float = 1e-3
    rho_m: float = 0.3
    w_base: tuple[float, float] = (1.0, 0.09)
    w_arm_pos: float = 1.0
    w_arm_rot: float = 0.09
    window_back: int = 5
    window_ahead: int = 200
    arm_reference: ArmReference = "plan"
    lead_tol_m: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("k_r", "k_b", "k_a"):
            _check_range(f"controller.{name}", getattr(self, name), 1e-6, 1e3)
        _check_range("controller.k_null", self.k_null, 0.0, 1e3)
        _check_range("controller.k_posture", self.k_posture, 0.0, 1e3)
        _check_range("controller.damping", self.damping, 0.0, 1.0)
        _check_range("controller.rho_m", self.rho_m, 0.0, 10.0)
        _check_range("controller.lead_tol_m", self.lead_tol_m, 0.0, 1.0)
        if self.arm_reference not in ("world", "plan"):
            raise BadConfigError(
                f"controller.arm_reference = {self.arm_reference!r}: expected 'world' or 'plan'"
            )
        if self.window_back < 1 or self.window_ahead < 1:
            raise BadConfigError("controller.window_back and window_ahead: expected >= 1")


def _check_range(name: str, value: float, lo: float, hi: float) -> None:
    if not (lo <= value <= hi):  # also rejects NaN
        raise BadConfigError(f"{name} = {value}: expected a value in [{lo}, {hi}]")


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file, turning every failure into a BadConfigError naming the file."""
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError as err:
        raise BadConfigError(f"{path}: no such file") from err
    except IsADirectoryError as err:
        raise BadConfigError(f"{path}: is a directory, expected a TOML file") from err
    except tomllib.TOMLDecodeError as err:
        raise BadConfigError(f"{path}: not valid TOML ({err})") from err
    except UnicodeDecodeError as err:
        raise BadConfigError(f"{path}: not a text file") from err


T = TypeVar("T")


def settings_from_table(cls: type[T], table: Mapping[str, Any], where: str) -> T:
    """Build a frozen settings dataclass from a TOML table, rejecting unknown keys.

    Args:
        cls: the dataclass type.
        table: the TOML table.
        where: how to name the table in errors, e.g. ``"scenario.toml [plant]"``.
    """
    if not isinstance(table, Mapping):
        raise BadConfigError(f"{where}: expected a table")
    known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        if key not in known:
            raise BadConfigError(
                f"{where}: unknown key {key!r}; expected one of {', '.join(sorted(known))}"
            )
        default = known[key].default
        kwargs[key] = _coerce(value, None if default is MISSING else default, f"{where} {key}")
    try:
        return cls(**kwargs)
    except TypeError as err:
        raise BadConfigError(f"{where}: {err}") from err


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise BadConfigError(f"{where} = {value!r}: expected true or false")
        return value
    if isinstance(default, int) and not isinstance(default, bool):
        if not isinstance(value, int) or isinstance(value, bool):
            raise BadConfigError(f"{where} = {value!r}: expected an integer")
        return value
    if isinstance(default, float) or default is None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            if default is None and isinstance(value, list | str):
                return tuple(value) if isinstance(value, list) else value
            raise BadConfigError(f"{where} = {value!r}: expected a number")
        return float(value)
    if isinstance(default, tuple):
        if not isinstance(value, list) or len(value) != len(default):
            raise BadConfigError(f"{where} = {value!r}: expected a list of {len(default)} values")
        return tuple(_coerce(v, d, where) for v, d in zip(value, default, strict=True))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise BadConfigError(f"{where} = {value!r}: expected a string")
        return value
    return value


def number_list(value: Any, n: int | None, where: str) -> tuple[float, ...]:
    """A TOML list of n finite numbers (any length when n is None), as floats.

    Raises:
        BadConfigError: naming ``where`` and the value.
    """
    if (
        not isinstance(value, list)
        or (n is not None and len(value) != n)
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    ):
        size = f"{n} " if n is not None else ""
        raise BadConfigError(f"{where} = {value!r}: expected a list of {size}numbers")
    return tuple(float(v) for v in value)


def load_robot_config(path: Path | None = None) -> RobotConfig:
    """Read and validate a robot TOML (the shipped "msu" robot when ``path`` is None).

    Raises:
        BadConfigError: naming the file and key at fault.
    """
    path = DEFAULT_ROBOT_TOML if path is None else Path(path)
    data = read_toml(path)
    allowed = {"name", "urdf", "ee_frame", "home", "wheel_joints", "base", "mount"}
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
    mount = settings_from_table(MountSettings, data.get("mount", {}), f"{path} [mount]")
    wheel_joints = data.get("wheel_joints", ["left_wheel_joint", "right_wheel_joint"])
    if (
        not isinstance(wheel_joints, list)
        or len(wheel_joints) != 2
        or not all(isinstance(w, str) for w in wheel_joints)
    ):
        raise BadConfigError(f"{path}: wheel_joints = {wheel_joints!r}: expected two names")
    return RobotConfig(
        name=str(data.get("name", path.stem)),
        urdf_path=urdf_path,
        ee_frame=data["ee_frame"],
        home=number_list(data["home"], None, f"{path} home"),
        base=base,
        mount=mount,
        wheel_joints=(wheel_joints[0], wheel_joints[1]),
        source=path,
    )
