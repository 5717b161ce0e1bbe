"""What a live session produced: commands, Joy states, controller traces, its timing."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coordtool.core.commands import BlockEvent, BlockTarget, CommandStream
from coordtool.core.trace import ControllerTrace
from coordtool.errors import CoordtoolError
from coordtool.live.timing import TimingStats

__all__ = ["ControllerStatus", "JoySample", "LiveRecording", "LiveStatus"]


@dataclass(frozen=True, slots=True)
class JoySample:
    """The device state as a sensor_msgs/Joy carries it, at a step where it changed.

    Attributes:
        t_s: session time [s] of the step that received it.
        axes: (6,) normalised axes, spacenav_node's order (lin x y z, ang x y z), after
            idle zeroing.
        buttons: pressed state (0/1) of every button seen so far.
    """

    t_s: float
    axes: np.ndarray
    buttons: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class ControllerStatus:
    """One controller's live numbers: end-effector error [m] and s* [m] (NaN if none)."""

    name: str
    e_pos_m: float
    s_star_m: float


@dataclass(frozen=True, slots=True)
class LiveStatus:
    """What the live terminal line shows.

    Attributes:
        t_s: session time [s]; twist: (6,) the command now.
        blocked_base, blocked_arm: button-commanded obstacles.
        controllers: each controller's numbers.
        overruns: steps so far that missed their period.
        daemon_lost: spacenavd has gone away.
    """

    t_s: float
    twist: np.ndarray
    blocked_base: bool
    blocked_arm: bool
    controllers: tuple[ControllerStatus, ...]
    overruns: int
    daemon_lost: bool


@dataclass(frozen=True, slots=True)
class LiveRecording:
    """A finished live session.

    Attributes:
        t_s: (N,) step times [s] from the first step; twist: (N, 6) the command of each.
        dt_s: control period [s].
        joy: device states, one per step where an event arrived or the axes changed.
        traces: one per controller.
        stop_reason: why it ended (a StopReason value).
        timing: how well the schedule was kept.
        motion_events, button_events: events received.
        bytes_discarded: bytes left unread when the connection ended (a partial event, or
            everything after an event of unknown type).
        reader_error: why reading stopped early (an unknown event), else None.
        wall_t0_ns: wall-clock time [ns since the epoch] of the first step.
        socket: the daemon's socket.
    """

    t_s: np.ndarray
    twist: np.ndarray
    dt_s: float
    joy: tuple[JoySample, ...]
    traces: tuple[ControllerTrace, ...]
    stop_reason: str
    timing: TimingStats
    motion_events: int
    button_events: int
    bytes_discarded: int
    reader_error: str | None
    wall_t0_ns: int
    socket: str

    @property
    def steps(self) -> int:
        """Control steps recorded."""
        return int(self.t_s.size)

    @property
    def duration_s(self) -> float:
        """Session length [s]: steps times the period."""
        return self.steps * self.dt_s

    def commands(self) -> CommandStream:
        """The twists as an operator command stream, each held for one period.

        Raises:
            CoordtoolError: the session took no step.
        """
        if self.steps == 0:
            raise CoordtoolError(f"recording from {self.socket}: stopped before its first step")
        return CommandStream(self.t_s, self.twist, float(self.t_s[-1] + self.dt_s))

    def blocks(self) -> tuple[BlockEvent, ...]:
        """The button-commanded obstacles as events a replay can take (`--block`).

        Each runs from half a period before its first blocked step to half a period
        before its first free step, so that a replay at the same rate blocks exactly the
        same steps whatever the rounding of its grid.
        """
        if not self.traces or self.steps == 0:
            return ()
        trace, half = self.traces[0], 0.5 * self.dt_s
        out = []
        for target, flags in ((BlockTarget.BASE, trace.blocked_base),
                              (BlockTarget.ARM, trace.blocked_arm)):  # fmt: skip
            edges = np.diff(np.concatenate([[0], flags.astype(np.int8), [0]]))
            starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            out += [
                BlockEvent(target, max(0.0, a * self.dt_s - half), b * self.dt_s - half)
                for a, b in zip(starts.tolist(), ends.tolist(), strict=True)
            ]
        return tuple(sorted(out, key=lambda e: e.start_s))
