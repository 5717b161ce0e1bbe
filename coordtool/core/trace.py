"""One controller's closed-loop run as typed arrays, and its timeseries table."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    pass

__all__ = ["TIMESERIES_COLUMNS", "ControllerTrace", "TraceRecorder"]

POSE = ("x", "y", "z", "roll", "pitch", "yaw")


def timeseries_columns(n_joints: int) -> list[str]:
    """Column order of timeseries.parquet for an arm of n_joints."""
    return [
        "controller",
        "t",
        *POSE,
        *(f"{c}_d" for c in POSE),
        "e_pos",
        "e_yaw",
        "e_rot",
        "e_contour",
        "lag",
        "s_d",
        "s_star",
        "s_a",
        "s_b",
        "u_l",
        "u_r",
        *(f"u_{i + 1}" for i in range(n_joints)),
        "base_x",
        "base_y",
        "base_theta",
        *(f"q_{i + 1}" for i in range(n_joints)),
        "blocked_base",
        "blocked_arm",
    ]


TIMESERIES_COLUMNS = timeseries_columns(7)


@dataclass(frozen=True, slots=True)
class ControllerTrace:
    """Per-step arrays of one controller's run (N steps, n arm joints).

    Attributes:
        controller: its name ("traditional", "perceptive", "recorded", ...).
        t_s: (N,) time [s].
        pose, pose_ref: (N, 6) actual and reference end-effector pose, world,
            x y z [m] roll pitch yaw [rad].
        e_pos [m], e_yaw [rad, wrapped], e_rot [rad], e_contour [m], lag [s]: (N,) errors.
        s_d, s_star, s_a, s_b: (N,) operator progress and perceptive references [m].
        u: (N, 2+n) commanded motor velocities (pre-saturation) [rad/s].
        base: (N, 3) measured base pose; q: (N, n) measured joints.
        blocked_base, blocked_arm: (N,) obstacle flags.
        progress: (N,) fraction of the desired path reached.
        tail_s: time after the operator's last command until the path was completed and
            the end-effector at rest; None if that did not happen within the run.
    """

    controller: str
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
    progress: np.ndarray
    tail_s: float | None

    @property
    def steps(self) -> int:
        """Number of control steps."""
        return int(self.t_s.size)

    def columns(self, rows: slice = slice(None)) -> list[tuple[str, np.ndarray]]:
        """(name, (K,) view) of every column of timeseries.parquet but "controller", in order.

        Args:
            rows: the steps wanted (K of them); the arrays are views, not copies.
        """
        n = self.q.shape[1]
        named: dict[str, np.ndarray] = {"t": self.t_s[rows]}
        for i, c in enumerate(POSE):
            named[c] = self.pose[rows, i]
            named[f"{c}_d"] = self.pose_ref[rows, i]
        for name in ("e_pos", "e_yaw", "e_rot", "e_contour", "lag", "s_d", "s_star", "s_a", "s_b"):
            named[name] = getattr(self, name)[rows]
        named["u_l"], named["u_r"] = self.u[rows, 0], self.u[rows, 1]
        for i in range(n):
            named[f"u_{i + 1}"] = self.u[rows, 2 + i]
            named[f"q_{i + 1}"] = self.q[rows, i]
        named["base_x"], named["base_y"], named["base_theta"] = self.base[rows].T
        named["blocked_base"] = self.blocked_base[rows]
        named["blocked_arm"] = self.blocked_arm[rows]
        return [(c, named[c]) for c in timeseries_columns(n)[1:]]


class TraceRecorder:
    """Preallocated per-step buffers that become a ControllerTrace."""

    def __init__(self, capacity: int, n_joints: int) -> None:
        self.n = 0
        self.f = np.full((capacity, 22), np.nan)  # t, pose 6, ref 6, errors 5, s 4
        self.u = np.empty((capacity, 2 + n_joints))
        self.base = np.empty((capacity, 3))
        self.q = np.empty((capacity, n_joints))
        self.blocked = np.zeros((capacity, 2), dtype=bool)
        self.progress = np.empty(capacity)

    def next_row(self) -> np.ndarray:
        """The float row (22,) of the next step, growing the buffers when full."""
        if self.n == self.f.shape[0]:
            self._grow()
        return self.f[self.n]

    def record(
        self,
        u: np.ndarray,
        base: np.ndarray,
        q: np.ndarray,
        blocked_base: bool,
        blocked_arm: bool,
        progress: float,
    ) -> None:
        """Fill the rest of the row started by next_row and close it."""
        n = self.n
        self.u[n] = u
        self.base[n] = base
        self.q[n] = q
        self.blocked[n] = (blocked_base, blocked_arm)
        self.progress[n] = progress
        self.n = n + 1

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
            t_s=f[:, 0],
            pose=f[:, 1:7],
            pose_ref=f[:, 7:13],
            e_pos=f[:, 13],
            e_yaw=f[:, 14],
            e_rot=f[:, 15],
            e_contour=f[:, 16],
            lag=f[:, 17],
            s_d=f[:, 18],
            s_star=f[:, 19],
            s_a=f[:, 20],
            s_b=f[:, 21],
            u=self.u[:n],
            base=self.base[:n],
            q=self.q[:n],
            blocked_base=self.blocked[:n, 0],
            blocked_arm=self.blocked[:n, 1],
            progress=self.progress[:n],
            tail_s=tail_s,
        )
