"""Error metrics of a run (RMS and max over the operator's session, command peaks, completion)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType

import numpy as np

from coordtool.core.control.reference import desired_path_from
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs
from coordtool.core.settings import ControllerSettings
from coordtool.core.state import Measurement
from coordtool.core.trace import ControllerTrace

__all__ = [
    "AT_LIMIT_FRACTION",
    "LIMIT_METRICS",
    "METRIC_NAMES",
    "METRIC_REFERENCES",
    "ControllerMetrics",
    "TimeReference",
    "controller_metrics",
    "limit_time_s",
    "manipulability_min",
    "time_errors",
    "time_reference",
]


AT_LIMIT_FRACTION = 0.01  # a joint this fraction of its range from a limit is at the limit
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


@dataclass(frozen=True, slots=True)
class TimeReference:
    """The time-based desired pose r^d(t) on a control grid (N steps).

    Attributes:
        t_s: (N,) control instants [s].
        p: (N, 3) desired end-effector position [m], world.
        R: (N, 3, 3) desired end-effector orientation, world.
    """

    t_s: np.ndarray
    p: np.ndarray
    R: np.ndarray


def time_reference(
    robot: MobileManipulator, control: ControllerSettings, inputs: SimInputs, steps: int
) -> TimeReference:
    """r^d(t): the commands integrated from the initial pose, as the traditional controller's.

    Args:
        robot: the robot (FK of the initial state).
        control: rho_m and the windows of the desired path.
        inputs: the commands, initial state and rate.
        steps: control steps to cover (the longest trace's).
    """
    t0, dt = inputs.window_s[0], inputs.dt_s
    base, q = np.asarray(inputs.initial.base, float), np.asarray(inputs.initial.q, float)
    initial = Measurement(base, 0.0, q)
    path = desired_path_from(robot, control, initial, t0)
    t = t0 + np.arange(steps) * dt
    twists = inputs.commands.sample(t)
    p, R = np.empty((steps, 3)), np.empty((steps, 3, 3))
    for k in range(steps):
        p[k], R[k] = path.p, path.R
        path.advance(twists[k], dt)
        if k % 4096 == 4095:  # the nodes behind are never looked at again
            path.release_before(len(path) - 2)
    return TimeReference(t, p, R)


def _rotations(rpy: np.ndarray) -> np.ndarray:
    """(N, 3, 3) R = Rz(yaw) Ry(pitch) Rx(roll) of (N, 3) roll, pitch, yaw (Pinocchio's rpy)."""
    cr, sr = np.cos(rpy[:, 0]), np.sin(rpy[:, 0])
    cp, sp = np.cos(rpy[:, 1]), np.sin(rpy[:, 1])
    cy, sy = np.cos(rpy[:, 2]), np.sin(rpy[:, 2])
    R = np.empty((rpy.shape[0], 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = -sp, cp * sr, cp * cr
    return R


def time_errors(
    trace: ControllerTrace, ref: TimeReference
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K,) position [m], yaw (wrapped) [rad] and rotation [rad] errors against r^d(t).

    The trace's steps are the reference's first K = min(steps) instants; the errors are
    |p_d - p|, yaw_d - yaw wrapped to [-pi, pi) and |log(R_d R^T)|, as a controller's own.
    """
    n = min(trace.steps, ref.t_s.size)
    p, R = trace.pose[:n, :3], _rotations(trace.pose[:n, 3:])
    e_pos = np.linalg.norm(ref.p[:n] - p, axis=1)
    R_d = ref.R[:n]
    yaw_d = np.arctan2(R_d[:, 1, 0], R_d[:, 0, 0])
    e_yaw = (yaw_d - trace.pose[:n, 5] + np.pi) % (2 * np.pi) - np.pi
    cos = (np.einsum("nij,nij->n", R_d, R) - 1.0) / 2.0  # trace(R_d R^T) = sum R_d * R
    e_rot = np.arccos(np.clip(cos, -1.0, 1.0))
    return e_pos, e_yaw, e_rot


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else 0.0


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else 0.0


def _step_durations(t_s: np.ndarray) -> np.ndarray:
    """(N,) how long each row holds: to the next row, the last one as long as the one before."""
    if t_s.size < 2:
        return np.zeros(t_s.size)
    dt = np.diff(t_s)
    return np.append(dt, dt[-1])


def limit_time_s(robot: MobileManipulator, t_s: np.ndarray, q: np.ndarray) -> float:
    """Time [s] any joint of q (N, n) spends within AT_LIMIT_FRACTION of its range of a limit.

    Continuous joints have no limit.
    """
    bounded = np.isfinite(robot.q_max - robot.q_min)
    if not bounded.any() or not t_s.size:
        return 0.0
    lo, hi = robot.q_min[bounded], robot.q_max[bounded]
    near = AT_LIMIT_FRACTION * (hi - lo)
    qb = q[:, bounded]
    at_limit = ((qb - lo <= near) | (hi - qb <= near)).any(axis=1)
    return float(_step_durations(t_s)[at_limit].sum())


def manipulability_min(robot: MobileManipulator, q: np.ndarray) -> float:
    """The arm's smallest manipulability sqrt(det(J_a J_a^T)) over the postures q (N, n)."""
    if not q.shape[0]:
        return math.nan
    return min(robot.manipulability(robot.arm(qk).J_a) for qk in q)


def controller_metrics(
    trace: ControllerTrace,
    window_s: tuple[float, float],
    reference: TimeReference | None = None,
    robot: MobileManipulator | None = None,
) -> ControllerMetrics:
    """Metrics of one trace over the operator's session window [t0, t1].

    Args:
        trace: the controller's run.
        window_s: (first command, end of the last command) [s]; the same for every
            controller, so the length of the settle tail cannot change the errors.
        reference: r^d(t) on the control grid, for the time_* errors (NaN without it).
        robot: the robot that ran, for limit_time_s and manipulability_min (NaN without).
    """
    t0, t1 = window_s
    w = (trace.t_s >= t0 - 1e-9) & (trace.t_s <= t1 + 1e-9)
    timed: dict[str, float] = {}
    if reference is not None:
        e_pos, e_yaw, e_rot = time_errors(trace, reference)
        wt = w[: e_pos.size]
        for key, e in (("pos", e_pos), ("yaw", e_yaw), ("rot", e_rot)):
            unit = "m" if key == "pos" else "rad"
            timed[f"time_{key}_rms_{unit}"] = _rms(e[wt])
            timed[f"time_{key}_max_{unit}"] = _max_abs(e[wt])
    if robot is not None:
        timed["limit_time_s"] = limit_time_s(robot, trace.t_s[w], trace.q[w])
        timed["manipulability_min"] = manipulability_min(robot, trace.q[w])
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
        **timed,
    )
