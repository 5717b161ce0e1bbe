"""Typed, frozen contents of one result directory: run facts, metrics and series."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordtool.core.metrics import ControllerMetrics as Metrics
from coordtool.core.trace import StepArrays

__all__ = [
    "BlockInterval",
    "ControllerMetrics",
    "ControllerSeries",
    "RobotLimits",
    "Run",
    "RunInfo",
    "Setting",
    "SettingsGroup",
]


@dataclass(frozen=True, slots=True)
class ControllerMetrics:
    """One controller's entry of metrics.json: its name and its metrics (null read as NaN).

    Error statistics cover the operator's window; command peaks cover the whole run.
    """

    name: str
    values: Metrics
    reference: str = ""  # what its own errors are measured against ("" in older files)


@dataclass(frozen=True, slots=True)
class BlockInterval:
    """An obstacle event: ``target`` ("base" or "arm") is stopped during [start_s, end_s)."""

    target: str
    start_s: float
    end_s: float


@dataclass(frozen=True, slots=True)
class RobotLimits:
    """The robot's name and the speed limits drawn beside the commands."""

    name: str
    wheel_speed_limit_rad_s: float
    joint_velocity_limit_rad_s: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class Setting:
    """One flattened setting, e.g. ``base.wheel_radius_m`` = ``0.2667``."""

    key: str
    value: str


@dataclass(frozen=True, slots=True)
class SettingsGroup:
    """A titled list of settings (robot, plant, controllers)."""

    title: str
    items: tuple[Setting, ...]


@dataclass(frozen=True, slots=True)
class RunInfo:
    """The facts of metrics.json other than the per-controller numbers."""

    scenario: str
    source: str
    source_sha256: str | None
    coordtool_version: str
    duration_s: float
    window_s: tuple[float, float]
    events: tuple[BlockInterval, ...]
    seed: int | None
    rate_hz: float
    robot: RobotLimits
    settings: tuple[SettingsGroup, ...]
    metrics: tuple[ControllerMetrics, ...]


@dataclass(frozen=True, slots=True, eq=False)
class ControllerSeries(StepArrays):
    """The time series of one controller (its rows of timeseries.parquet), as arrays.

    The fields are the StepArrays of its trace, read back; the properties are the views
    the report draws.

    Attributes:
        name: controller name.
    """

    name: str

    @property
    def t(self) -> np.ndarray:
        """(N,) time [s]."""
        return self.t_s

    @property
    def x(self) -> np.ndarray:
        """(N,) actual end-effector x [m]."""
        return self.pose[:, 0]

    @property
    def y(self) -> np.ndarray:
        """(N,) actual end-effector y [m]."""
        return self.pose[:, 1]

    @property
    def yaw(self) -> np.ndarray:
        """(N,) actual end-effector yaw [rad]."""
        return self.pose[:, 5]

    @property
    def x_d(self) -> np.ndarray:
        """(N,) reference end-effector x [m]."""
        return self.pose_ref[:, 0]

    @property
    def y_d(self) -> np.ndarray:
        """(N,) reference end-effector y [m]."""
        return self.pose_ref[:, 1]

    @property
    def u_wheel(self) -> np.ndarray:
        """(N, 2) commanded wheel speeds u_l, u_r [rad/s]."""
        return self.u[:, :2]

    @property
    def u_joint(self) -> np.ndarray:
        """(N, n) commanded joint speeds u_1..u_n [rad/s]."""
        return self.u[:, 2:]

    @property
    def base_x(self) -> np.ndarray:
        """(N,) measured base x [m]."""
        return self.base[:, 0]

    @property
    def base_y(self) -> np.ndarray:
        """(N,) measured base y [m]."""
        return self.base[:, 1]


@dataclass(frozen=True, slots=True, eq=False)
class Run:
    """One loaded result directory.

    Attributes:
        directory: where it was read from.
        label: short unique name for the page (the directory name, or more if ambiguous).
        info: metrics.json facts and numbers.
        series: one entry per controller, in display order.
    """

    directory: Path
    label: str
    info: RunInfo
    series: tuple[ControllerSeries, ...]

    @property
    def controllers(self) -> tuple[str, ...]:
        """Controller names in display order."""
        return tuple(s.name for s in self.series)

    @property
    def t_end_s(self) -> float:
        """Time of the last step of any controller."""
        return max(float(s.t[-1]) for s in self.series if s.t.size)

    def metrics_of(self, name: str) -> ControllerMetrics | None:
        """The metrics of controller ``name``, or None if the run has no such controller."""
        return next((m for m in self.info.metrics if m.name == name), None)

    def series_of(self, name: str) -> ControllerSeries | None:
        """The series of controller ``name``, or None if the run has no such controller."""
        return next((s for s in self.series if s.name == name), None)
