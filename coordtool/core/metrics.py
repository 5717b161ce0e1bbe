"""Error metrics of a run (RMS and max over the operator's session, command peaks, completion)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType
from typing import Protocol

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
    "MetricsAccumulator",
    "ReferenceRows",
    "TimeReference",
    "TimeReferenceStream",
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

    def rows(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """(K, 3) p and (K, 3, 3) R of steps a..b (fewer where the reference ends)."""
        return self.p[a:b], self.R[a:b]


class ReferenceRows(Protocol):
    """r^d(t) by step index: a TimeReference, or a TimeReferenceStream read in order."""

    def rows(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]: ...


class TimeReferenceStream:
    """r^d(t) computed block by block, as time_reference computes it whole.

    rows(a, b) must be asked for in order (a the previous b); nothing per step of the
    whole run is kept.
    """

    def __init__(
        self, robot: MobileManipulator, control: ControllerSettings, inputs: SimInputs
    ) -> None:
        self.t0_s, self.dt_s = inputs.window_s[0], inputs.dt_s
        base, q = np.asarray(inputs.initial.base, float), np.asarray(inputs.initial.q, float)
        initial = Measurement(base, 0.0, q)
        self.path = desired_path_from(robot, control, initial, self.t0_s)
        self.commands = inputs.commands
        self.k = 0

    def rows(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """(b - a, 3) p and (b - a, 3, 3) R of steps a..b; a must be the previous call's b."""
        if a != self.k or b < a:
            raise ValueError(f"TimeReferenceStream: steps {a}..{b} asked for after {self.k}")
        path, dt = self.path, self.dt_s
        twists = self.commands.sample(self.t0_s + np.arange(a, b) * dt)
        p, R = np.empty((b - a, 3)), np.empty((b - a, 3, 3))
        for i, k in enumerate(range(a, b)):
            p[i], R[i] = path.p, path.R
            path.advance(twists[i], dt)
            if k % 4096 == 4095:  # the nodes behind are never looked at again
                path.release_before(len(path) - 2)
        self.k = b
        return p, R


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
    t = inputs.window_s[0] + np.arange(steps) * inputs.dt_s
    p, R = TimeReferenceStream(robot, control, inputs).rows(0, steps)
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
    return _time_errors(trace.pose[:n], ref.p[:n], ref.R[:n])


def _time_errors(
    pose: np.ndarray, p_d: np.ndarray, R_d: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """time_errors of the poses (K, 6) against p_d (K, 3), R_d (K, 3, 3), row by row."""
    p, R = pose[:, :3], _rotations(pose[:, 3:])
    e_pos = np.linalg.norm(p_d - p, axis=1)
    yaw_d = np.arctan2(R_d[:, 1, 0], R_d[:, 0, 0])
    e_yaw = (yaw_d - pose[:, 5] + np.pi) % (2 * np.pi) - np.pi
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


class _Sum:
    """A sum of values given in pieces, the same whatever the pieces (numpy's within chunks).

    The values are summed CHUNK at a time in the order given, each chunk by np.sum, then
    the chunk sums one after the other: how the values are split between calls to add
    does not change a bit of the result.
    """

    CHUNK = 4096

    def __init__(self) -> None:
        self._buf = np.empty(self.CHUNK)
        self._n = 0
        self._chunks: list[float] = []
        self.count = 0

    def add(self, x: np.ndarray) -> None:
        """Append the values x (K,)."""
        self.count += x.size
        i = 0
        while i < x.size:
            k = min(self.CHUNK - self._n, x.size - i)
            self._buf[self._n : self._n + k] = x[i : i + k]
            self._n += k
            i += k
            if self._n == self.CHUNK:
                self._chunks.append(float(np.sum(self._buf)))
                self._n = 0

    @property
    def total(self) -> float:
        """The sum of every value added (0.0 for none)."""
        total = 0.0
        for c in self._chunks:
            total += c
        return total + float(np.sum(self._buf[: self._n]))


class _Rms:
    """sqrt(sum x^2 / K) of values given in pieces (0.0 for none)."""

    def __init__(self) -> None:
        self._sum = _Sum()

    def add(self, x: np.ndarray) -> None:
        self._sum.add(np.square(x))

    @property
    def value(self) -> float:
        n = self._sum.count
        return math.sqrt(self._sum.total / n) if n else 0.0


class _MaxAbs:
    """max |x| of values given in pieces (0.0 for none; NaN if any is NaN)."""

    def __init__(self) -> None:
        self.value = 0.0
        self._any = False

    def add(self, x: np.ndarray) -> None:
        if x.size:
            m = float(np.max(np.abs(x)))
            self.value = m if not self._any else float(np.maximum(self.value, m))
            self._any = True


_ERRORS = ("pos", "yaw", "rot", "contour", "lag")


class MetricsAccumulator:
    """One controller's ControllerMetrics from its rows given block after block, in order.

    Nothing per step of the run is kept: sums, extremes and the last row. Every metric
    is the same whatever the blocks (a whole trace is one block): see _Sum.

    Args:
        window_s: (first command, end of the last command) [s], as controller_metrics.
        reference: r^d(t) by step index, for the time_* errors (NaN without it); a
            TimeReferenceStream must be this accumulator's own.
        robot: the robot that ran, for limit_time_s and manipulability_min (NaN without).
    """

    def __init__(
        self,
        window_s: tuple[float, float],
        reference: ReferenceRows | None = None,
        robot: MobileManipulator | None = None,
    ) -> None:
        self.window_s, self.reference, self.robot = window_s, reference, robot
        self.steps = 0
        self._rms = {key: _Rms() for key in _ERRORS[:4]}
        self._max = {key: _MaxAbs() for key in _ERRORS}
        self._time_rms = {key: _Rms() for key in _ERRORS[:3]}
        self._time_max = {key: _MaxAbs() for key in _ERRORS[:3]}
        self._wheel, self._joint = _MaxAbs(), _MaxAbs()
        self._progress = 0.0
        self._limit = _Sum()  # durations of the rows at a limit, all but the last row's
        self._last: tuple[float, bool, float] | None = None  # (t, at limit, dt before it)
        self._manip = math.nan
        self._manip_any = False
        if robot is not None:
            bounded = np.isfinite(robot.q_max - robot.q_min)
            self._bounded = bounded
            lo, hi = robot.q_min[bounded], robot.q_max[bounded]
            self._lo, self._hi, self._near = lo, hi, AT_LIMIT_FRACTION * (hi - lo)

    def add(self, block: ControllerTrace) -> None:
        """The next rows of the run (views are not kept)."""
        a, k = self.steps, block.steps
        self.steps += k
        if not k:
            return
        t0, t1 = self.window_s
        w = (block.t_s >= t0 - 1e-9) & (block.t_s <= t1 + 1e-9)
        for key, values in (
            ("pos", block.e_pos),
            ("yaw", block.e_yaw),
            ("rot", block.e_rot),
            ("contour", block.e_contour),
        ):
            self._rms[key].add(values[w])
            self._max[key].add(values[w])
        self._max["lag"].add(block.lag[w])
        if self.reference is not None:
            p_d, R_d = self.reference.rows(a, a + k)
            n = p_d.shape[0]
            if n:
                errors = _time_errors(block.pose[:n], p_d, R_d)
                for key, e in zip(_ERRORS[:3], errors, strict=True):
                    self._time_rms[key].add(e[w[:n]])
                    self._time_max[key].add(e[w[:n]])
        self._wheel.add(block.u[:, :2].ravel())
        self._joint.add(block.u[:, 2:].ravel())
        self._progress = float(block.progress[-1])
        if self.robot is not None:
            self._add_limits(block.t_s[w], block.q[w])

    def _add_limits(self, t_s: np.ndarray, q: np.ndarray) -> None:
        """limit_time_s and manipulability_min, continued over the window's rows t_s, q."""
        robot = self.robot
        assert robot is not None
        for qk in q:
            m = robot.manipulability(robot.arm(qk).J_a)
            if not self._manip_any or m < self._manip:
                self._manip, self._manip_any = m, True
        if not t_s.size or not self._bounded.any():
            return
        qb = q[:, self._bounded]
        at = ((qb - self._lo <= self._near) | (self._hi - qb <= self._near)).any(axis=1)
        if self._last is not None:
            t_s = np.concatenate([[self._last[0]], t_s])
            at = np.concatenate([[self._last[1]], at])
        if t_s.size < 2:
            self._last = (float(t_s[-1]), bool(at[-1]), math.nan)
            return
        dt = np.diff(t_s)
        self._limit.add(dt[at[:-1]])
        self._last = (float(t_s[-1]), bool(at[-1]), float(dt[-1]))

    def result(self, tail_s: float | None) -> ControllerMetrics:
        """The metrics of every row added; tail_s as the trace's."""
        timed: dict[str, float] = {}
        if self.reference is not None:
            for key in _ERRORS[:3]:
                unit = "m" if key == "pos" else "rad"
                timed[f"time_{key}_rms_{unit}"] = self._time_rms[key].value
                timed[f"time_{key}_max_{unit}"] = self._time_max[key].value
        if self.robot is not None:
            timed["limit_time_s"] = self._limit_time()
            timed["manipulability_min"] = self._manip
        r, m = self._rms, self._max
        return ControllerMetrics(
            pos_rms_m=r["pos"].value,
            pos_max_m=m["pos"].value,
            yaw_rms_rad=r["yaw"].value,
            yaw_max_rad=m["yaw"].value,
            rot_rms_rad=r["rot"].value,
            rot_max_rad=m["rot"].value,
            contour_rms_m=r["contour"].value,
            contour_max_m=m["contour"].value,
            lag_max_s=m["lag"].value,
            cmd_wheel_peak_rad_s=self._wheel.value,
            cmd_joint_peak_rad_s=self._joint.value,
            path_completed=self._progress if self.steps else 0.0,
            tail_s=tail_s,
            steps=self.steps,
            **timed,
        )

    def _limit_time(self) -> float:
        """limit_time_s: the last row holds as long as the one before it."""
        if self._last is None or not self._bounded.any():
            return 0.0
        total = self._limit.total
        _, at_limit, dt_last = self._last
        if at_limit and math.isfinite(dt_last):
            total += dt_last
        return total


def controller_metrics(
    trace: ControllerTrace,
    window_s: tuple[float, float],
    reference: TimeReference | None = None,
    robot: MobileManipulator | None = None,
) -> ControllerMetrics:
    """Metrics of one trace over the operator's session window [t0, t1].

    The same as a MetricsAccumulator given the trace in any number of blocks.

    Args:
        trace: the controller's run.
        window_s: (first command, end of the last command) [s]; the same for every
            controller, so the length of the settle tail cannot change the errors.
        reference: r^d(t) on the control grid, for the time_* errors (NaN without it).
        robot: the robot that ran, for limit_time_s and manipulability_min (NaN without).
    """
    acc = MetricsAccumulator(window_s, reference, robot)
    acc.add(trace)
    return acc.result(trace.tail_s)
