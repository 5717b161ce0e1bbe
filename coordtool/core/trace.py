"""One controller's closed-loop run as typed arrays, recorded row by row."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Protocol

import numpy as np

from coordtool.kernels.control import record_row

__all__ = [
    "BLOCK_ROWS",
    "ROW",
    "ROW_FIELDS",
    "ROW_WIDTH",
    "ControllerTrace",
    "StepArrays",
    "StreamedRun",
    "TraceRecorder",
    "TraceSink",
]

ROW_FIELDS: tuple[tuple[str, int | slice], ...] = (
    ("t_s", 0),
    ("pose", slice(1, 7)),
    ("pose_ref", slice(7, 13)),
    ("e_pos", 13),
    ("e_yaw", 14),
    ("e_rot", 15),
    ("e_contour", 16),
    ("lag", 17),
    ("s_d", 18),
    ("s_star", 19),
    ("s_a", 20),
    ("s_b", 21),
)
"""Where each float field of a step sits in TraceRecorder's row (kernels.control.record_row
fills it in this order)."""
ROW = MappingProxyType(dict(ROW_FIELDS))
ROW_WIDTH = 22
BLOCK_ROWS = 16_384  # rows a streaming recorder hands its sink at a time (~5 MB for 7 joints)


@dataclass(frozen=True, slots=True, eq=False)
class StepArrays:
    """The per-step arrays of one controller's run (N steps, n arm joints): the columns of
    timeseries.parquet (results.schema.timeseries_columns names the field of each).

    Attributes:
        t_s: (N,) time [s].
        pose, pose_ref: (N, 6) actual and reference end-effector pose, world,
            x y z [m] roll pitch yaw [rad].
        e_pos [m], e_yaw [rad, wrapped], e_rot [rad], e_contour [m], lag [s]: (N,) errors;
            lag: how far behind the operator's timing the end-effector is.
        s_d, s_star, s_a, s_b: (N,) operator progress and perceptive references [m] (NaN
            where a controller has none).
        u: (N, 2+n) commanded motor velocities u_l, u_r, u_1..u_n (pre-saturation) [rad/s].
        base: (N, 3) measured base x [m], y [m], theta [rad]; q: (N, n) measured joints [rad].
        blocked_base, blocked_arm: (N,) bool, whether an obstacle stops that part.
    """

    t_s: np.ndarray
    pose: np.ndarray
    pose_ref: np.ndarray
    e_pos: np.ndarray
    e_yaw: np.ndarray
    e_rot: np.ndarray
    e_contour: np.ndarray
    lag: np.ndarray
    s_d: np.ndarray
    s_star: np.ndarray
    s_a: np.ndarray
    s_b: np.ndarray
    u: np.ndarray
    base: np.ndarray
    q: np.ndarray
    blocked_base: np.ndarray
    blocked_arm: np.ndarray

    @property
    def steps(self) -> int:
        """Number of control steps."""
        return int(self.t_s.size)


@dataclass(frozen=True, slots=True)
class ControllerTrace(StepArrays):
    """One controller's run as the loop recorded it: its StepArrays and what follows.

    Attributes:
        controller: its name (a core.control name, a plug-in's, or RECORDED).
        progress: (N,) fraction of the desired path reached.
        tail_s: time after the operator's last command until the path was completed and
            the end-effector at rest; None if that did not happen within the run.
    """

    controller: str
    progress: np.ndarray
    tail_s: float | None


class TraceSink(Protocol):
    """Where a streamed run's rows go while it runs, block after block (results/ writes them).

    The core calls it with arrays only; the files are written by the sink's owner.
    """

    def write(self, block: ControllerTrace) -> None:
        """The next rows of one controller's run, in order (block.tail_s is None).

        The arrays are views of buffers the recorder reuses after the call returns:
        copy what is kept.
        """
        ...


@dataclass(frozen=True, slots=True)
class StreamedRun:
    """What is left of a run streamed into a TraceSink: its name, size and end.

    Attributes:
        controller: its name; steps: rows written to the sink.
        t_last_s: time of the last row [s] (NaN for none).
        tail_s: as ControllerTrace.tail_s.
    """

    controller: str
    steps: int
    t_last_s: float
    tail_s: float | None


class TraceRecorder:
    """Preallocated per-step buffers that become a ControllerTrace, or stream to a sink.

    Without a sink the buffers grow to hold the whole run (finish returns it); with one,
    they hold `capacity` rows, handed to the sink as a block whenever they are full and at
    close, so memory does not grow with the run.
    """

    def __init__(
        self,
        capacity: int,
        n_joints: int,
        sink: TraceSink | None = None,
        controller: str = "",
    ) -> None:
        self.n = 0
        self.flushed = 0  # rows already handed to the sink
        self.sink = sink
        self.controller = controller
        self._t_last = float("nan")
        self.f = np.full((capacity, ROW_WIDTH), np.nan)  # laid out as ROW_FIELDS
        self.u = np.empty((capacity, 2 + n_joints))
        self.base = np.empty((capacity, 3))
        self.q = np.empty((capacity, n_joints))
        self.blocked = np.zeros((capacity, 2), dtype=bool)
        self.progress = np.empty(capacity)

    def next_row(self) -> np.ndarray:
        """The float row (ROW_WIDTH,) of the next step (see ROW), growing the buffers when full."""
        if self.n == self.f.shape[0]:
            if self.sink is None:
                self._grow()
            else:
                self._flush()
        return self.f[self.n]

    def free_rows(self) -> int:
        """Rows the buffers take before they are full (at least 1: full ones are handed
        to the sink or grown first), for a compiled loop writing rows n.. itself."""
        if self.n == self.f.shape[0]:
            self.next_row()
        return self.f.shape[0] - self.n

    def record_pose(
        self,
        t_s: float,
        T: np.ndarray,
        p_ref: np.ndarray,
        R_ref: np.ndarray,
        e_contour: float,
        lag: float,
        s_d: float,
        s_star: float = float("nan"),
        s_a: float = float("nan"),
        s_b: float = float("nan"),
    ) -> np.ndarray:
        """Start the next step's row: time, the pose T (4, 4) against the reference.

        The errors against the reference (p_ref (3,), R_ref (3, 3)) are computed here:
        e_pos, e_yaw (wrapped to [-pi, pi)) and e_rot = |log(R_ref R^T)|; poses are kept
        as x y z roll pitch yaw (Pinocchio's matrixToRpy). record() closes the row.

        Returns:
            (ROW_WIDTH,) the float row (see ROW).
        """
        row = self.next_row()
        record_row(row, t_s, T, p_ref, R_ref, e_contour, lag, s_d, s_star, s_a, s_b)
        return row

    def record(
        self,
        u: np.ndarray,
        base: np.ndarray,
        q: np.ndarray,
        blocked_base: bool,
        blocked_arm: bool,
        progress: float,
    ) -> None:
        """Fill the rest of the row started by record_pose (or next_row) and close it."""
        n = self.n
        self.u[n] = u
        self.base[n] = base
        self.q[n] = q
        self.blocked[n] = (blocked_base, blocked_arm)
        self.progress[n] = progress
        self.n = n + 1

    @property
    def steps(self) -> int:
        """Rows recorded so far (those handed to the sink included)."""
        return self.flushed + self.n

    def _flush(self) -> None:
        """Hand the rows held to the sink and start the buffers over."""
        if self.sink is None or self.n == 0:
            return
        block = self.finish(self.controller, None)
        self._t_last = float(block.t_s[-1])
        self.sink.write(block)
        self.flushed += self.n
        self.n = 0

    def close(self, tail_s: float | None) -> StreamedRun:
        """Hand the last rows to the sink: the streamed run's summary."""
        self._flush()
        return StreamedRun(self.controller, self.steps, self._t_last, tail_s)

    def _grow(self) -> None:
        for name in ("f", "u", "base", "q", "blocked", "progress"):
            old = getattr(self, name)
            new = np.empty((2 * old.shape[0], *old.shape[1:]), dtype=old.dtype)
            new[: old.shape[0]] = old
            setattr(self, name, new)

    def finish(self, controller: str, tail_s: float | None) -> ControllerTrace:
        """The first n rows, as views of the buffers (no copy: long runs stay in memory once)."""
        n, f = self.n, self.f[: self.n]
        return ControllerTrace(
            controller=controller,
            **{name: f[:, at] for name, at in ROW_FIELDS},
            u=self.u[:n],
            base=self.base[:n],
            q=self.q[:n],
            blocked_base=self.blocked[:n, 0],
            blocked_arm=self.blocked[:n, 1],
            progress=self.progress[:n],
            tail_s=tail_s,
        )
