"""The operator's command stream: end-effector twists held until the next sample."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol, TypeAlias

import numpy as np

from coordtool.core.run_limits import MAX_SPEED
from coordtool.errors import BadConfigError

__all__ = [
    "CHECK_ROWS",
    "BlockEvent",
    "BlockTarget",
    "CommandStream",
    "Commands",
    "GeneratedCommands",
    "InitialState",
    "TwistRows",
]

CHECK_ROWS = 16_384  # samples a GeneratedCommands checks at a time


def _check_shapes(t_s: np.ndarray, twist_shape: tuple[int, ...]) -> None:
    if t_s.ndim != 1 or twist_shape != (t_s.size, 6) or t_s.size == 0:
        raise BadConfigError(
            f"commands: expected (N,) times and (N, 6) twists with N >= 1, got "
            f"{t_s.shape} and {twist_shape}"
        )


def _check_twists(t_s: np.ndarray, twist: np.ndarray) -> None:
    """The twists (K, 6) of the samples at t_s (K,) are finite and at most MAX_SPEED."""
    if not (np.all(np.isfinite(t_s)) and np.all(np.isfinite(twist))):
        raise BadConfigError("commands: times and twists must be finite")
    big = np.flatnonzero(np.abs(twist).max(axis=1) > MAX_SPEED)
    if big.size:  # absurd, and beyond what the closed loop's arithmetic is safe with
        i = int(big[0])
        raise BadConfigError(
            f"commands: the twist at t = {t_s[i]:.3f} s reaches "
            f"{np.abs(twist[i]).max():.3g}; expected at most {MAX_SPEED:g} (m/s, rad/s)"
        )


def _check_times(t_s: np.ndarray, t_end_s: float) -> None:
    if np.any(np.diff(t_s) <= 0) or not t_end_s > t_s[-1]:
        raise BadConfigError("commands: times must increase and end before t_end_s")


def _clipped(a: int, b: int, n: int) -> tuple[int, int]:
    """Samples a..b clipped to 0..n (a negative one is 0, not counted from the end)."""
    a = min(max(a, 0), n)
    return a, min(max(b, a), n)


def _held(
    t_s: np.ndarray, t_end_s: float, rows: Callable[[int, int], np.ndarray], at: np.ndarray
) -> np.ndarray:
    """Twists (M, 6) held at times `at` (M,) of samples at t_s whose twists rows(a, b) gives:
    zero before the first and after t_end_s."""
    idx = np.searchsorted(t_s, at, side="right") - 1
    k = np.clip(idx, 0, None)
    lo = int(k.min()) if k.size else 0
    out = rows(lo, int(k.max()) + 1 if k.size else 0)[k - lo]  # indexing copies
    out[(idx < 0) | (at >= t_end_s)] = 0.0
    return out


class _Held:
    """What both kinds of commands derive from their t_s, t_end_s and rows(a, b)."""

    __slots__ = ()
    t_s: np.ndarray
    t_end_s: float
    rows: Callable[[int, int], np.ndarray]  # each kind's own method

    @property
    def t_start_s(self) -> float:
        """Time of the first operator command."""
        return float(self.t_s[0])

    @property
    def samples(self) -> int:
        """N, the number of samples."""
        return int(self.t_s.size)

    def sample(self, t_s: np.ndarray) -> np.ndarray:
        """Twists (M, 6) held at times t_s (M,); zero before the first and after t_end_s."""
        return _held(self.t_s, self.t_end_s, self.rows, t_s)


@dataclass(frozen=True, slots=True)
class CommandStream(_Held):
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
        _check_shapes(self.t_s, self.twist.shape)
        _check_twists(self.t_s, self.twist)
        _check_times(self.t_s, self.t_end_s)

    def rows(self, a: int, b: int) -> np.ndarray:
        """(K, 6) the twists of samples a..b (a view), a and b clipped to 0..N: K = b - a
        within them, none where the range is empty or outside (as GeneratedCommands.rows)."""
        a, b = _clipped(a, b, self.samples)
        return self.twist[a:b]


class TwistRows(Protocol):
    """Twists made when asked for, block by block (core.hand.HandTwists)."""

    @property
    def samples(self) -> int:
        """N, the number of samples."""
        ...

    def rows(self, a: int, b: int) -> np.ndarray:
        """(b - a, 6) the twists of samples a..b (0 <= a <= b <= N)."""
        ...


@dataclass(frozen=True, slots=True)
class GeneratedCommands(_Held):
    """A CommandStream whose twists are made when asked for (a generator's), not held.

    Of the session it holds only t_s (8 bytes a sample, against 56 for a CommandStream);
    rows(a, b) and sample(t_s) give the numbers a CommandStream of the same twists gives,
    bit for bit. Checked as a CommandStream is, CHECK_ROWS samples at a time, in order (for
    a core.hand.HandTwists, the one run of the hand over the session at construction).

    Attributes:
        t_s: (N,) increasing sample times [s]; twists: their twists, (N, 6) in all.
        t_end_s: as CommandStream's.
    """

    t_s: np.ndarray
    twists: TwistRows
    t_end_s: float

    def __post_init__(self) -> None:
        _check_shapes(self.t_s, (self.twists.samples, 6))
        for a in range(0, self.t_s.size, CHECK_ROWS):
            b = min(a + CHECK_ROWS, self.t_s.size)
            _check_twists(self.t_s[a:b], self.twists.rows(a, b))
        _check_times(self.t_s, self.t_end_s)

    @property
    def twist(self) -> np.ndarray:
        """(N, 6) every twist, made whole (48 bytes a sample: the loop and the log take
        rows)."""
        return self.twists.rows(0, self.samples)

    def rows(self, a: int, b: int) -> np.ndarray:
        """(K, 6) the twists of samples a..b, made now, a and b clipped to 0..N: K = b - a
        within them, none where the range is empty or outside (as CommandStream.rows)."""
        return self.twists.rows(*_clipped(a, b, self.samples))


Commands: TypeAlias = CommandStream | GeneratedCommands
"""An operator's commands: held whole (a log's, a live session's) or made in blocks."""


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
