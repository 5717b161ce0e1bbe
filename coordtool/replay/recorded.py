"""What a recorded robot did, as a ControllerTrace with the errors simulate reports."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from coordtool.core.commands import BlockTarget
from coordtool.core.contour import PathTracker
from coordtool.core.control import RECORDED
from coordtool.core.control.base import RELEASE_BEHIND
from coordtool.core.control.reference import DesiredPath
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import COMPLETE_FRACTION, RELEASE_EVERY, REST_SPEED_MPS, SimInputs
from coordtool.core.settings import ControllerSettings
from coordtool.core.trace import (
    BLOCK_ROWS,
    ControllerTrace,
    StreamedRun,
    TraceRecorder,
    TraceSink,
)

__all__ = ["RECORDED", "MeasuredMotion", "MotionSource", "recorded_trace", "stream_recorded"]


@dataclass(frozen=True, slots=True)
class MeasuredMotion:
    """Measured states of a robot on one time base (N samples, n arm joints).

    Attributes:
        t_s: (N,) sample times [s], non-decreasing.
        q: (N, n) arm joints [rad].
        base: (N, 3) base pose x [m], y [m], theta [rad] (unwrapped), world.
        u: (N, 2 + n) motor velocities the log reports [rad/s]: wheels (left, right; zero
            when the log has none) then joints.
    """

    t_s: np.ndarray
    q: np.ndarray
    base: np.ndarray
    u: np.ndarray

    def around(self, t_lo_s: float, t_hi_s: float) -> MeasuredMotion:
        """The samples that interpolation at times in [t_lo_s, t_hi_s] uses: all of them."""
        del t_lo_s, t_hi_s
        return self


class MotionSource(Protocol):
    """Measured motion given a time window at a time (MeasuredMotion, or one read from files).

    Attributes:
        t_s: (N,) every sample's time [s], non-decreasing.
    """

    @property
    def t_s(self) -> np.ndarray: ...

    def around(self, t_lo_s: float, t_hi_s: float) -> MeasuredMotion:
        """The samples in [t_lo_s, t_hi_s] and the nearest one beyond each end (if any):
        interpolated at times in the window, they give what the whole motion gives."""
        ...


def _on_grid(t_s: np.ndarray, values: np.ndarray, grid_s: np.ndarray) -> np.ndarray:
    """(M, k) values (N, k) linearly interpolated at grid_s (M,), held beyond the ends."""
    return np.column_stack([np.interp(grid_s, t_s, values[:, j]) for j in range(values.shape[1])])


def _grid_steps(inputs: SimInputs, motion: MotionSource) -> int:
    """Control steps of the recorded entry: to the end of the measurements or of the tail."""
    t_last = min(float(motion.t_s[-1]), inputs.window_s[1] + inputs.tail_max_s)
    return max(1, math.floor((t_last - inputs.window_s[0]) * inputs.rate_hz + 1e-9) + 1)


def _record(
    robot: MobileManipulator,
    control: ControllerSettings,
    inputs: SimInputs,
    motion: MotionSource,
    rec: TraceRecorder,
) -> float | None:
    """Record the measured robot's rows into rec, BLOCK_ROWS instants at a time; tail_s."""
    dt, (t0, t_end) = inputs.dt_s, inputs.window_s
    n = _grid_steps(inputs, motion)
    path: DesiredPath | None = None
    tracker: PathTracker | None = None
    blocks = {t: [e for e in inputs.events if e.target is t] for t in BlockTarget}
    p_prev: np.ndarray | None = None
    for a in range(0, n, BLOCK_ROWS):
        grid = t0 + np.arange(a, min(a + BLOCK_ROWS, n)) * dt
        near = motion.around(float(grid[0]), float(grid[-1]))
        q = _on_grid(near.t_s, near.q, grid)
        base = _on_grid(near.t_s, near.base, grid)
        u = _on_grid(near.t_s, near.u, grid)
        twists = inputs.commands.sample(grid)
        if path is None:
            path = DesiredPath(
                robot.fk(base[0], q[0]), t0, control.rho_m, control.window_back,
                control.window_ahead,
            )  # fmt: skip
            tracker = PathTracker(path)
        assert tracker is not None
        for i in range(grid.size):
            t = float(grid[i])
            p_d, R_d = path.p.copy(), path.R.copy()
            s_d = path.length
            path.advance(twists[i], dt)
            T = robot.fk(base[i], q[i])
            p, R = T[:3, 3], T[:3, :3]
            contour, s_ee, lag = tracker.update(p, R, t)
            if (a + i) % RELEASE_EVERY == 0:  # as ClosedLoop: nodes far behind go unused
                path.release_before(tracker.k - RELEASE_BEHIND)
            length = path.length
            progress = 1.0 if length <= 0.0 else min(1.0, s_ee / length)
            rec.record_pose(t, T, p_d, R_d, contour, lag, s_d)
            blocked = [any(e.active(t) for e in blocks[b]) for b in BlockTarget]
            rec.record(u[i], base[i], q[i], blocked[0], blocked[1], progress)
            speed = math.nan if p_prev is None else float(np.linalg.norm(p - p_prev)) / dt
            p_prev = p
            if t >= t_end and progress >= COMPLETE_FRACTION and speed < REST_SPEED_MPS:
                return t - t_end
    return None


def recorded_trace(
    robot: MobileManipulator,
    control: ControllerSettings,
    inputs: SimInputs,
    motion: MotionSource,
) -> ControllerTrace:
    """The measured robot on the control grid, with errors as ClosedLoop computes them.

    The measured joints and base pose are interpolated linearly onto the control grid
    (from the first command on), the end-effector pose is their FK, and the errors are
    taken against the time-based desired path r_d(t) integrated from the same commands
    with the same DesiredPath and PathTracker as sim.ClosedLoop, so that every metric
    means what it means for the traditional controller. The trace ends when the
    end-effector has completed the path and is at rest after the last command, when the
    measurements end, or after inputs.tail_max_s.

    Args:
        robot: the robot (FK).
        control: rho_m and the projection windows of the desired path.
        inputs: the commands, rate and events of the replay.
        motion: the measured states.
    """
    rec = TraceRecorder(_grid_steps(inputs, motion), robot.n_joints)
    tail_s = _record(robot, control, inputs, motion, rec)
    return rec.finish(RECORDED, tail_s)


def stream_recorded(
    robot: MobileManipulator,
    control: ControllerSettings,
    inputs: SimInputs,
    motion: MotionSource,
    sink: TraceSink,
    block_rows: int = BLOCK_ROWS,
) -> StreamedRun:
    """recorded_trace's rows handed to sink in blocks of block_rows instead of kept."""
    rec = TraceRecorder(block_rows, robot.n_joints, sink, RECORDED)
    return rec.close(_record(robot, control, inputs, motion, rec))
