"""The metrics of one controller's run, as metrics.json names them."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType

__all__ = ["LIMIT_METRICS", "METRIC_NAMES", "METRIC_REFERENCES", "ControllerMetrics"]

LIMIT_METRICS = ("limit_time_s", "manipulability_min")


@dataclass(frozen=True, slots=True)
class ControllerMetrics:
    """The metrics of one controller, as in metrics.json.

    Error statistics cover the window (the operator's session); command peaks the whole run.
    METRIC_REFERENCES says what each error is measured against: pos_*, yaw_* and rot_*
    against the entry's own reference (r^d(t) for the traditional controller and the
    recorded robot, r^d(s*) for the perceptive one), time_* against the time-based
    reference r^d(t) for every entry alike, contour_* and lag against the desired path.
    limit_time_s: time in the window with any joint within AT_LIMIT_FRACTION of its range
    from a limit; manipulability_min: the arm's smallest sqrt(det(J_a J_a^T)) in the window.
    """

    pos_rms_m: float
    pos_max_m: float
    yaw_rms_rad: float
    yaw_max_rad: float
    rot_rms_rad: float
    rot_max_rad: float
    contour_rms_m: float
    contour_max_m: float
    lag_max_s: float
    cmd_wheel_peak_rad_s: float
    cmd_joint_peak_rad_s: float
    path_completed: float
    tail_s: float | None
    steps: int
    time_pos_rms_m: float = math.nan
    time_pos_max_m: float = math.nan
    time_yaw_rms_rad: float = math.nan
    time_yaw_max_rad: float = math.nan
    time_rot_rms_rad: float = math.nan
    time_rot_max_rad: float = math.nan
    limit_time_s: float = math.nan
    manipulability_min: float = math.nan

    def to_json(self) -> dict[str, float | int | None]:
        """A JSON-ready mapping with the metric names of metrics.json."""
        return asdict(self)


METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in fields(ControllerMetrics))

_OWN = "own reference (controllers.<name>.reference: r^d(t) or r^d(s*))"
_TIME = "r^d(t): the operator's commands integrated in time from the initial pose"
_PATH = "the desired path: distance to its closest point"
# What each error metric is measured against, as metrics.json's "error_references" says.
METRIC_REFERENCES = MappingProxyType(
    {
        "pos_rms_m": _OWN,
        "pos_max_m": _OWN,
        **{f"{k}_{s}_rad": _OWN for k in ("yaw", "rot") for s in ("rms", "max")},
        **{f"time_{k}": _TIME for k in ("pos_rms_m", "pos_max_m")},
        **{f"time_{k}_{s}_rad": _TIME for k in ("yaw", "rot") for s in ("rms", "max")},
        "contour_rms_m": _PATH,
        "contour_max_m": _PATH,
        "lag_max_s": "the desired path: how long ago r^d(t) left the point reached",
    }
)
