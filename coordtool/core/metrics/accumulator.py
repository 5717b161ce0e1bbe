"""A controller's metrics from its rows, whole or block after block."""

from __future__ import annotations

import math

import numpy as np

from coordtool.core.kinematics import MobileManipulator
from coordtool.core.metrics.limits import AT_LIMIT_FRACTION, manipulability_min
from coordtool.core.metrics.model import ControllerMetrics
from coordtool.core.metrics.reference import ReferenceRows, TimeReference, pose_errors
from coordtool.core.metrics.stats import ChunkedSum, RunningMaxAbs, RunningRms
from coordtool.core.trace import ControllerTrace

__all__ = ["ADD_ROWS", "MetricsAccumulator", "controller_metrics"]

_ERRORS = ("pos", "yaw", "rot", "contour", "lag")
ADD_ROWS = 2048
"""Rows a block is taken in at a time: the temporaries of 16,384 (a streamed block: the
arm's Jacobians for manipulability_min, r^d(t), the errors) were 13 MiB, a long run's peak."""


class MetricsAccumulator:
    """One controller's ControllerMetrics from its rows given block after block, in order.

    Nothing per step of the run is kept: sums, extremes and the last row. Every metric
    is the same whatever the blocks (a whole trace is one block): see stats.ChunkedSum.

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
        self._rms = {key: RunningRms() for key in _ERRORS[:4]}
        self._max = {key: RunningMaxAbs() for key in _ERRORS}
        self._time_rms = {key: RunningRms() for key in _ERRORS[:3]}
        self._time_max = {key: RunningMaxAbs() for key in _ERRORS[:3]}
        self._wheel, self._joint = RunningMaxAbs(), RunningMaxAbs()
        self._progress = 0.0
        self._limit = ChunkedSum()  # durations of the rows at a limit, all but the last row's
        self._last: tuple[float, bool, float] | None = None  # (t, at limit, dt before it)
        self._manip = math.nan
        self._manip_any = False
        if robot is not None:
            bounded = np.isfinite(robot.q_max - robot.q_min)
            self._bounded = bounded
            lo, hi = robot.q_min[bounded], robot.q_max[bounded]
            self._lo, self._hi, self._near = lo, hi, AT_LIMIT_FRACTION * (hi - lo)

    def add(self, block: ControllerTrace) -> None:
        """The next rows of the run (views are not kept), ADD_ROWS at a time."""
        for lo in range(0, block.steps, ADD_ROWS):
            self._add_rows(block, slice(lo, lo + ADD_ROWS))

    def _add_rows(self, block: ControllerTrace, rows: slice) -> None:
        """The rows of block at rows (a slice of at least one row)."""
        t_s = block.t_s[rows]
        a, k = self.steps, t_s.size
        self.steps += k
        t0, t1 = self.window_s
        w = (t_s >= t0 - 1e-9) & (t_s <= t1 + 1e-9)
        for key, values in (
            ("pos", block.e_pos),
            ("yaw", block.e_yaw),
            ("rot", block.e_rot),
            ("contour", block.e_contour),
        ):
            kept = values[rows][w]
            self._rms[key].add(kept)
            self._max[key].add(kept)
        self._max["lag"].add(block.lag[rows][w])
        if self.reference is not None:
            p_d, R_d = self.reference.rows(a, a + k)
            n = p_d.shape[0]
            if n:
                errors = pose_errors(block.pose[rows][:n], p_d, R_d)
                for key, e in zip(_ERRORS[:3], errors, strict=True):
                    kept = e[w[:n]]
                    self._time_rms[key].add(kept)
                    self._time_max[key].add(kept)
        u = block.u[rows]
        self._wheel.add(u[:, :2].ravel())
        self._joint.add(u[:, 2:].ravel())
        self._progress = float(block.progress[rows][-1])
        if self.robot is not None:
            self._add_limits(t_s[w], block.q[rows][w])

    def _add_limits(self, t_s: np.ndarray, q: np.ndarray) -> None:
        """limit_time_s and manipulability_min, continued over the window's rows t_s, q."""
        robot = self.robot
        assert robot is not None
        if q.shape[0]:
            m = manipulability_min(robot, q)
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
