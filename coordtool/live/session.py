"""The real-time recording session: spacenavd events drive simulated robots at the control rate."""

from __future__ import annotations

import gc
import math
import threading
import time
from collections.abc import Callable
from enum import StrEnum

import numpy as np

from coordtool.core.commands import InitialState
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import ClosedLoop
from coordtool.core.run_limits import MAX_DURATION_S
from coordtool.core.trace import ROW
from coordtool.errors import BadConfigError
from coordtool.live.buttons import BlockButtons
from coordtool.live.clock import Clock, MonotonicClock
from coordtool.live.mapping import AxisMapper
from coordtool.live.protocol import ButtonEvent, MotionEvent, SpacenavClient
from coordtool.live.recording import ControllerStatus, JoySample, LiveRecording, LiveStatus
from coordtool.live.settings import RecordSettings
from coordtool.live.timing import TimingRecorder
from coordtool.logs.buffers import RowBuffer

__all__ = ["RecordSession", "StopReason"]

_E_POS, _S_STAR = ROW["e_pos"], ROW["s_star"]  # columns of ClosedLoop.step's row


class StopReason(StrEnum):
    """Why a recording ended."""

    DURATION = "duration reached"
    INTERRUPTED = "interrupted"
    DAEMON_LOST = "spacenavd went away"
    BAD_EVENT = "spacenavd sent an event of unknown type"
    LIMIT = f"the longest session reached ({MAX_DURATION_S:g} s)"


class RecordSession:
    """Drives one simulated robot per controller from a spacenavd connection, in real time.

    Each control period: sleep until its deadline on the clock, read every event received
    since the last period, map the axes to a twist and step every controller's closed loop
    with it and the button-commanded blocking. Simulated time is k / rate_hz from the
    first step; a stall longer than settings.max_catch_up_s restarts the schedule rather
    than running the missed steps in a burst.
    """

    def __init__(
        self,
        client: SpacenavClient,
        robot: MobileManipulator,
        settings: RecordSettings,
        *,
        duration_s: float | None = None,
        clock: Clock | None = None,
        stop: threading.Event | None = None,
        on_status: Callable[[LiveStatus], None] | None = None,
    ) -> None:
        """Set up the session (the robots start at settings.initial_*).

        Args:
            client: the connection to spacenavd.
            robot: the simulated robot.
            settings: rate, controllers, mapping, buttons, plant and gains.
            duration_s: stop after this much simulated time; None = until stopped (at
                most core.run_limits' run size, which record_to_mcap checks it against).
            clock: the pace; real time by default.
            stop: set it (e.g. from a SIGINT handler) to end the recording cleanly.
            on_status: told the live status every settings.status_every_s.
        """
        q0 = robot.home if settings.initial_q is None else np.asarray(settings.initial_q, float)
        if q0.size != robot.n_joints:
            raise BadConfigError(
                f"initial q has {q0.size} values; the robot has {robot.n_joints} joints"
            )
        self.client, self.robot, self.settings = client, robot, settings
        self.controllers = settings.controllers
        self.duration_s = duration_s
        self.clock = clock if clock is not None else MonotonicClock()
        self.stop = stop if stop is not None else threading.Event()
        self.on_status = on_status
        self.initial = InitialState(np.asarray(settings.initial_base, float), q0)
        self.mapper = AxisMapper(settings.spacenav)
        self.buttons = BlockButtons(settings.buttons)

    def run(self) -> LiveRecording:
        """Record until the duration, the stop event, Ctrl-C or the daemon's end.

        Returns:
            Everything received and simulated up to then.
        """
        s = self.settings
        dt = s.dt_s
        # without a duration the session still ends at the longest run coordtool takes:
        # every step of it is held until it is written
        length_s = MAX_DURATION_S if self.duration_s is None else self.duration_s
        n_max = max(1, math.ceil(length_s / dt - 1e-9))
        cap = 4096 if self.duration_s is None else n_max + 1
        loops = [
            ClosedLoop(c, self.robot, s.plant, s.control, self.initial, 0.0, dt, s.seed, cap)
            for c in self.controllers
        ]
        twists = RowBuffer(6, cap)  # "time" is the step index; no object per step
        joy: list[JoySample] = []
        timing = TimingRecorder(dt)
        counts = {"motion": 0, "button": 0}
        status_every = max(1, round(s.status_every_s / dt))
        last_axes = np.full(6, np.nan)
        gc.freeze()  # the setup's objects: out of the collector's way while it runs
        wall_t0_ns = time.time_ns()
        start = self.clock.now_s()
        deadline = start
        reason = StopReason.DURATION if self.duration_s is not None else StopReason.LIMIT
        k = 0
        try:
            while k < n_max:
                self.clock.sleep_until(deadline)
                woke = self.clock.now_s()
                late = woke - deadline
                if late > s.max_catch_up_s:
                    timing.resync()
                    deadline = woke
                t = k * dt
                events = self.client.poll()
                for ev in events:
                    if isinstance(ev, MotionEvent):
                        self.mapper.motion(ev, woke)
                        counts["motion"] += 1
                    elif isinstance(ev, ButtonEvent):
                        self.buttons.button(ev)
                        counts["button"] += 1
                axes = self.mapper.axes(woke)  # idle is judged in real time
                if events or not np.array_equal(axes, last_axes):
                    joy.append(JoySample(t, axes, tuple(self.buttons.pressed)))
                    last_axes = axes
                twist = self.mapper.twist(axes)
                twists.append(k, twist)
                rows = [
                    loop.step(twist, self.buttons.blocked_base, self.buttons.blocked_arm)
                    for loop in loops
                ]
                k += 1
                timing.step(late, self.clock.now_s() - woke)
                if self.on_status is not None and k % status_every == 0:
                    self.on_status(self._status(t, twist, loops, rows, timing))
                if self.client.closed:
                    bad = self.client.error is not None
                    reason = StopReason.BAD_EVENT if bad else StopReason.DAEMON_LOST
                    break
                if self.stop.is_set():
                    reason = StopReason.INTERRUPTED
                    break
                deadline += dt
        except KeyboardInterrupt:  # without a SIGINT handler, Ctrl-C lands here
            reason = StopReason.INTERRUPTED
        finally:
            gc.unfreeze()
        return LiveRecording(
            t_s=np.arange(len(twists)) * dt,
            twist=twists.values().copy(),
            dt_s=dt,
            joy=tuple(joy),
            traces=tuple(loop.trace(tail_s=None) for loop in loops),
            stop_reason=reason.value,
            timing=timing.finish(),
            motion_events=counts["motion"],
            button_events=counts["button"],
            bytes_discarded=self.client.bytes_discarded,
            reader_error=self.client.error,
            wall_t0_ns=wall_t0_ns,
            socket=str(self.client.path),
        )

    def _status(
        self,
        t: float,
        twist: np.ndarray,
        loops: list[ClosedLoop],
        rows: list[np.ndarray],
        timing: TimingRecorder,
    ) -> LiveStatus:
        return LiveStatus(
            t_s=t,
            twist=twist.copy(),
            blocked_base=self.buttons.blocked_base,
            blocked_arm=self.buttons.blocked_arm,
            controllers=tuple(
                ControllerStatus(loop.name, float(row[_E_POS]), float(row[_S_STAR]))
                for loop, row in zip(loops, rows, strict=True)
            ),
            overruns=timing.overruns,
            daemon_lost=self.client.closed,
        )
