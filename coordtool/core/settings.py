"""Typed, validated settings of the robot, the plant and the controllers (frozen dataclasses)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

from coordtool.errors import BadConfigError

__all__ = [
    "BASE_MODELS",
    "ArmReference",
    "BaseModel",
    "BaseSettings",
    "ControllerSettings",
    "JointLimit",
    "MountSettings",
    "PlantSettings",
    "RobotConfig",
]

ArmReference = Literal["plan", "world"]
BaseModel = Literal["differential", "skid-steer"]
BASE_MODELS: tuple[BaseModel, ...] = ("differential", "skid-steer")


@dataclass(frozen=True, slots=True)
class BaseSettings:
    """Base geometry; both wheels of a side share one speed (eq. 9).

    Attributes:
        model: how the wheels move the base: a "differential" drive turns as its wheels
            say (in the plant and in odometry from wheel joints), a "skid-steer" base less,
            by the plant's turning efficiency.
        wheelbase_m: front-to-rear wheel distance; not used by the kinematics (eq. 7, 9).
    """

    wheel_radius_m: float
    track_width_m: float
    wheelbase_m: float | None = None
    wheel_speed_limit_rad_s: float = 8.0
    model: BaseModel = "differential"


@dataclass(frozen=True, slots=True)
class JointLimit:
    """The robot TOML's [joints.NAME]: limits replacing the URDF's (None keeps the URDF's).

    Attributes:
        lower, upper: position limits [rad or m]; velocity: speed limit [rad/s or m/s].
    """

    name: str
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None


@dataclass(frozen=True, slots=True)
class MountSettings:
    """Pose of the arm's mounting flange in the base frame."""

    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """A mobile manipulator: URDF, end-effector frame, arm chain, base and mount numbers.

    Attributes:
        arm_root: the link the arm starts at (None: the URDF's root link).
        locked: (joint, value) of the URDF's joints that are not arm joints.
        joint_limits: limits replacing the URDF's, per arm joint.
        mount: the arm root in the base frame.
    """

    name: str
    urdf_path: Path
    ee_frame: str
    home: tuple[float, ...]
    base: BaseSettings
    mount: MountSettings
    wheel_joints: tuple[str, str] = ("left_wheel_joint", "right_wheel_joint")
    source: Path | None = None
    joint_map: tuple[tuple[str, str], ...] = ()  # (log name, URDF name) of [joint_map]
    arm_root: str | None = None
    locked: tuple[tuple[str, float], ...] = ()
    joint_limits: tuple[JointLimit, ...] = ()


@dataclass(frozen=True, slots=True)
class PlantSettings:
    """The simulated robot: a slow, error-prone base and a fast, precise arm (Sec. IV).

    Attributes:
        tau_base_s: first-order lag of the wheel speeds (allowed 0.3-1.0 s).
        turning_efficiency: realised / commanded turning rate of a skid-steer base,
            i.e. nominal track / effective track (allowed 0.7-1.0; 1.0 turns exactly);
            a differential base always turns exactly.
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
            _check_range("plant.turning_efficiency", self.turning_efficiency, 0.7, 1.0)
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
        k_limit: null-space gain [1/s] pushing a joint out of the zone near its limits,
            with a velocity damper that keeps it off them, in both controllers and the
            plan (core.limits.LimitGuard); 0 turns both off (the paper's eq. 11).
        limit_zone: fraction of a joint's range at either end where k_limit acts.
        w_wheels, w_joints: weights of the wheels' and the joints' motion in the weighted
            pseudo-inverse (a larger weight moves that part less); 1 and 1: J^+ of eq. 11.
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
    k_limit: float = 1.0
    limit_zone: float = 0.1
    w_wheels: float = 1.0
    w_joints: float = 1.0

    def __post_init__(self) -> None:
        for name in ("k_r", "k_b", "k_a"):
            _check_range(f"controller.{name}", getattr(self, name), 1e-6, 1e3)
        _check_range("controller.k_null", self.k_null, 0.0, 1e3)
        _check_range("controller.k_posture", self.k_posture, 0.0, 1e3)
        _check_range("controller.damping", self.damping, 0.0, 1.0)
        _check_range("controller.rho_m", self.rho_m, 0.0, 10.0)
        _check_range("controller.lead_tol_m", self.lead_tol_m, 0.0, 1.0)
        _check_range("controller.k_limit", self.k_limit, 0.0, 1e3)
        _check_range("controller.limit_zone", self.limit_zone, 0.0, 0.45)
        _check_range("controller.w_wheels", self.w_wheels, 1e-3, 1e3)
        _check_range("controller.w_joints", self.w_joints, 1e-3, 1e3)
        if self.arm_reference not in ("world", "plan"):
            raise BadConfigError(
                f"controller.arm_reference = {self.arm_reference!r}: expected 'world' or 'plan'"
            )
        if self.window_back < 1 or self.window_ahead < 1:
            raise BadConfigError("controller.window_back and window_ahead: expected >= 1")


def _check_range(name: str, value: float, lo: float, hi: float) -> None:
    if not (lo <= value <= hi):  # also rejects NaN
        raise BadConfigError(f"{name} = {value}: expected a value in [{lo}, {hi}]")
