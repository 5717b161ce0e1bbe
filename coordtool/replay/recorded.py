"""What a recorded robot did, as a ControllerTrace with the errors simulate reports."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coordtool.core.commands import BlockTarget
from coordtool.core.contour import PathTracker
from coordtool.core.control import RECORDED
from coordtool.core.control.reference import DesiredPath
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import COMPLETE_FRACTION, REST_SPEED_MPS, SimInputs
from coordtool.core.settings import ControllerSettings
from coordtool.core.trace import ControllerTrace, TraceRecorder

__all__ = ["RECORDED", "MeasuredMotion", "recorded_trace"]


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


def _on_grid(t_s: np.ndarray, values: np.ndarray, grid_s: np.ndarray) -> np.ndarray:
    """(M, k) values (N, k) linearly interpolated at grid_s (M,), held beyond the ends."""
    return np.column_stack([np.interp(grid_s, t_s, values[:, j]) for j in range(values.shape[1])])


def recorded_trace(
    robot: MobileManipulator,
    control: ControllerSettings,
    inputs: SimInputs,
    motion: MeasuredMotion,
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
    dt, (t0, t_end) = inputs.dt_s, inputs.window_s
    t_last = min(float(motion.t_s[-1]), t_end + inputs.tail_max_s)
    n = max(1, math.floor((t_last - t0) * inputs.rate_hz + 1e-9) + 1)
    grid = t0 + np.arange(n) * dt
    q = _on_grid(motion.t_s, motion.q, grid)
    base = _on_grid(motion.t_s, motion.base, grid)
    u = _on_grid(motion.t_s, motion.u, grid)
    twists = inputs.commands.sample(grid)
    path = DesiredPath(
        robot.fk(base[0], q[0]), t0, control.rho_m, control.window_back, control.window_ahead
    )
    tracker = PathTracker(path)
    rec = TraceRecorder(n, robot.n_joints)
    blocks = {t: [e for e in inputs.events if e.target is t] for t in BlockTarget}
    p_prev: np.ndarray | None = None
    tail_s = None
    for k in range(n):
        t = float(grid[k])
        p_d, R_d = path.p.copy(), path.R.copy()
        s_d = path.length
        path.advance(twists[k], dt)
        T = robot.fk(base[k], q[k])
        p, R = T[:3, 3], T[:3, :3]
        contour, s_ee, lag = tracker.update(p, R, t)
        length = path.length
        progress = 1.0 if length <= 0.0 else min(1.0, s_ee / length)
        rec.record_pose(t, T, p_d, R_d, contour, lag, s_d)
        blocked = [any(e.active(t) for e in blocks[b]) for b in BlockTarget]
        rec.record(u[k], base[k], q[k], blocked[0], blocked[1], progress)
        speed = math.nan if p_prev is None else float(np.linalg.norm(p - p_prev)) / dt
        p_prev = p
        if t >= t_end and progress >= COMPLETE_FRACTION and speed < REST_SPEED_MPS:
            tail_s = t - t_end
            break
    return rec.finish(RECORDED, tail_s)
