"""Error metrics of a run (RMS and max over the operator's session, command peaks, completion)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from coordtool.core.trace import ControllerTrace

__all__ = ["METRIC_NAMES", "ControllerMetrics", "controller_metrics"]


@dataclass(frozen=True, slots=True)
class ControllerMetrics:
    """The metrics of one controller, as in metrics.json.

    Error statistics cover the window (the operator's session); command peaks the whole run.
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

    def to_json(self) -> dict[str, float | int | None]:
        """A JSON-ready mapping with the metric names of metrics.json."""
        return asdict(self)


METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in fields(ControllerMetrics))


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else 0.0


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else 0.0


def controller_metrics(trace: ControllerTrace, window_s: tuple[float, float]) -> ControllerMetrics:
    """Metrics of one trace over the operator's session window [t0, t1].

    Args:
        trace: the controller's run.
        window_s: (first command, end of the last command) [s]; the same for every
            controller, so the length of the settle tail cannot change the errors.
    """
    t0, t1 = window_s
    w = (trace.t_s >= t0 - 1e-9) & (trace.t_s <= t1 + 1e-9)
    return ControllerMetrics(
        pos_rms_m=_rms(trace.e_pos[w]),
        pos_max_m=_max_abs(trace.e_pos[w]),
        yaw_rms_rad=_rms(trace.e_yaw[w]),
        yaw_max_rad=_max_abs(trace.e_yaw[w]),
        rot_rms_rad=_rms(trace.e_rot[w]),
        rot_max_rad=_max_abs(trace.e_rot[w]),
        contour_rms_m=_rms(trace.e_contour[w]),
        contour_max_m=_max_abs(trace.e_contour[w]),
        lag_max_s=_max_abs(trace.lag[w]),
        cmd_wheel_peak_rad_s=_max_abs(trace.u[:, :2]),
        cmd_joint_peak_rad_s=_max_abs(trace.u[:, 2:]),
        path_completed=float(trace.progress[-1]) if trace.steps else 0.0,
        tail_s=trace.tail_s,
        steps=trace.steps,
    )
