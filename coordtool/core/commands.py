"""The operator's command stream: end-effector twists held until the next sample."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from coordtool.errors import BadConfigError

__all__ = ["MAX_COMMAND", "BlockEvent", "BlockTarget", "CommandStream", "InitialState"]

MAX_COMMAND = 1e3  # largest twist component an operator's command may have [m/s, rad/s]


@dataclass(frozen=True, slots=True)
class CommandStream:
    """Operator commands: world-aligned end-effector twists, zero-order held.

    Attributes:
        t_s: (N,) increasing sample times [s]; sample i holds over [t_s[i], t_s[i+1]).
        twist: (N, 6) commanded twist [vx, vy, vz, wx, wy, wz] (m/s, rad/s), world-aligned,
            at the end-effector point.
        t_end_s: time the last sample stops holding (the operator's session ends); after it
            the command is zero.
    """

    t_s: np.ndarray
    twist: np.ndarray
    t_end_s: float

    def __post_init__(self) -> None:
        if self.t_s.ndim != 1 or self.twist.shape != (self.t_s.size, 6) or self.t_s.size == 0:
            raise BadConfigError(
                f"commands: expected (N,) times and (N, 6) twists with N >= 1, got "
                f"{self.t_s.shape} and {self.twist.shape}"
            )
        if not (np.all(np.isfinite(self.t_s)) and np.all(np.isfinite(self.twist))):
            raise BadConfigError("commands: times and twists must be finite")
        big = np.flatnonzero(np.abs(self.twist).max(axis=1) > MAX_COMMAND)
        if big.size:  # absurd, and beyond what the closed loop's arithmetic is safe with
            i = int(big[0])
            raise BadConfigError(
                f"commands: the twist at t = {self.t_s[i]:.3f} s reaches "
                f"{np.abs(self.twist[i]).max():.3g}; expected at most {MAX_COMMAND:g} "
                "(m/s, rad/s)"
            )
        if np.any(np.diff(self.t_s) <= 0) or not self.t_end_s > self.t_s[-1]:
            raise BadConfigError("commands: times must increase and end before t_end_s")

    @property
    def t_start_s(self) -> float:
        """Time of the first operator command."""
        return float(self.t_s[0])

    def sample(self, t_s: np.ndarray) -> np.ndarray:
        """Twists (M, 6) held at times t_s (M,); zero before the first and after t_end_s."""
        idx = np.searchsorted(self.t_s, t_s, side="right") - 1
        out = self.twist[np.clip(idx, 0, None)].copy()
        out[(idx < 0) | (t_s >= self.t_end_s)] = 0.0
        return out


class BlockTarget(StrEnum):
    """Which subsystem an obstacle stops."""

    BASE = "base"
    ARM = "arm"


@dataclass(frozen=True, slots=True)
class BlockEvent:
    """An obstacle: the target does not move during [start_s, end_s)."""

    target: BlockTarget
    start_s: float
    end_s: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.start_s) and np.isfinite(self.end_s)) or not (
            0.0 <= self.start_s < self.end_s
        ):
            raise BadConfigError(
                f"block {self.target.value}:{self.start_s}-{self.end_s}: expected 0 <= start < end"
            )

    def active(self, t_s: float) -> bool:
        """Whether the obstacle stops its target at time t_s."""
        return self.start_s <= t_s < self.end_s

    def active_at(self, t_s: np.ndarray) -> np.ndarray:
        """`active` at each of the instants t_s (N,): (N,) bool."""
        return (self.start_s <= t_s) & (t_s < self.end_s)


@dataclass(frozen=True, slots=True)
class InitialState:
    """Where the robot starts: base pose (x_b, y_b, theta_b) and arm joints q."""

    base: np.ndarray
    q: np.ndarray
