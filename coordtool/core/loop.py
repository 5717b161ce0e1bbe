"""The closed loop: operator commands + controller + plant -> one trace per controller."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from coordtool.core.commands import BlockEvent, BlockTarget, Commands, InitialState
from coordtool.core.compiled_loop import loop_kernel, run_kernel
from coordtool.core.contour import PathTracker
from coordtool.core.control import DEFAULT_CONTROLLERS, NamedController, named
from coordtool.core.control.base import RELEASE_BEHIND
from coordtool.core.control.reference import DesiredPath
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.plant import Plant
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.state import Measurement
from coordtool.core.trace import BLOCK_ROWS, ControllerTrace, StreamedRun, TraceRecorder, TraceSink
from coordtool.errors import BadConfigError
from coordtool.kernels.loop import LoopKernel

__all__ = [
    "COMPLETE_FRACTION",
    "RELEASE_EVERY",
    "REST_SPEED_MPS",
    "ClosedLoop",
    "SimInputs",
    "max_steps",
    "run_controller",
    "simulate",
    "stream_controller",
]

COMPLETE_FRACTION = 0.999
REST_SPEED_MPS = 1e-3
RELEASE_EVERY = 64  # steps between releases of path nodes no window reaches


@dataclass(frozen=True, slots=True)
class SimInputs:
    """Everything a closed-loop run needs besides the robot and settings.

    Attributes:
        scenario: name for the results; source: where the inputs came from.
        commands: the operator's command stream (held whole or made in blocks).
        initial: the robot's initial base pose and joints.
        events: obstacles.
        rate_hz: control rate; tail_max_s: longest run after the last command.
        seed: seed of the plant's noise (the same for every controller).
    """

    scenario: str
    source: str
    commands: Commands
    initial: InitialState
    events: tuple[BlockEvent, ...] = ()
    rate_hz: float = 100.0
    tail_max_s: float = 20.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise BadConfigError(f"rate_hz = {self.rate_hz}: expected a positive number of Hz")
        if not (math.isfinite(self.tail_max_s) and self.tail_max_s >= 0):
            raise BadConfigError(f"tail_max_s = {self.tail_max_s}: expected >= 0")

    @property
    def dt_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz

    @property
    def window_s(self) -> tuple[float, float]:
        """The operator's session: first command to the end of the last."""
        return self.commands.t_start_s, self.commands.t_end_s


def _command_steps(inputs: SimInputs) -> int:
    """Control instants during the session (from the first command, every dt_s)."""
    t0, t1 = inputs.window_s
    return max(1, math.ceil((t1 - t0) * inputs.rate_hz - 1e-9))


def _blocked(events: Sequence[BlockEvent], target: BlockTarget, t_s: np.ndarray) -> np.ndarray:
    """(N,) bool: whether the target is blocked at each of the instants t_s (N,)."""
    flags = np.zeros(t_s.size, dtype=bool)
    for e in events:
        if e.target is target:
            flags |= e.active_at(t_s)
    return flags


class ClosedLoop:
    """One controller driving the plant, one operator command at a time.

    The same loop serves a known command stream (simulate, replay) and a live one
    (record): nothing is used before it has been commanded. Each `step` records one row,
    kept (`trace`) or, given a sink, handed to it in blocks of `capacity` rows (`close`).
    The controller is a built-in's name or a NamedController (a plug-in's class).
    """

    def __init__(
        self,
        controller: str | NamedController,
        robot: MobileManipulator,
        plant_settings: PlantSettings,
        control: ControllerSettings,
        initial: InitialState,
        t0_s: float,
        dt_s: float,
        seed: int,
        capacity: int = 4096,
        sink: TraceSink | None = None,
    ) -> None:
        chosen = named(controller)
        self.name = chosen.name
        self.robot = robot
        self.dt_s = dt_s
        self.t0_s = t0_s
        self.k = 0  # steps taken; time is t0 + k dt, exactly as the command grid's
        self.plant = Plant(robot, plant_settings, initial.base, initial.q, dt_s, seed)
        self.meas = self.plant.measure()
        self._noisy = plant_settings.measurement_noisy
        self.controller = chosen.cls(robot, control, self.meas, t0_s)
        path = getattr(self.controller, "desired", None)
        if not isinstance(path, DesiredPath):
            raise BadConfigError(
                f"controller {self.name!r}: its desired is {type(path).__name__}; expected the "
                "DesiredPath it integrates the commands into (core.control.reference)"
            )
        self.path = path
        self._tracker = PathTracker(self.path)
        self._rec = TraceRecorder(capacity, robot.n_joints, sink, self.name)
        self.progress = 0.0
        self._p = np.full((2, 3), np.nan)  # end-effector positions of the last two rows

    def step(self, twist: np.ndarray, blocked_base: bool, blocked_arm: bool) -> np.ndarray:
        """Control, record and advance the plant over one period under the command (6,).

        Returns:
            (ROW_WIDTH,) the float row just recorded, laid out as core.trace.ROW_FIELDS.
        """
        dt, t = self.dt_s, self.t_s
        s_d = self.path.length
        out = self.controller.step(twist, self.meas, dt)  # advances self.path by dt
        # the controller's pose from the measurement is the true one unless measurements are noisy
        T = self._true_pose() if self._noisy else out.T_world_ee
        p, R = T[:3, 3], T[:3, :3]
        tracker = self._tracker
        contour, s_ee, lag = tracker.update(p, R, t)
        if self.k % RELEASE_EVERY == 0:  # the path far behind the tracker is not used again
            mark = tracker.k - RELEASE_BEHIND
            self.controller.release_before(mark)
            # only this loop's tracker projects on the path's polyline: its nodes go behind
            # the tracker, whatever the controller keeps of the path's poses
            self.path.polyline.release_before(mark)
        length = self.path.length
        self.progress = 1.0 if length <= 0.0 else min(1.0, s_ee / length)
        rec = self._rec
        row = rec.record_pose(
            t, T, out.p_ref, out.R_ref, contour, lag, s_d, out.s_star, out.s_a, out.s_b
        )
        rec.record(out.u, self.meas.base, self.meas.q, blocked_base, blocked_arm, self.progress)
        self._p[self.k & 1] = row[1:4]
        self.plant.step(out.u, blocked_base, blocked_arm)
        self.meas = self.plant.measure()
        self.k += 1
        return row

    def kernel(self) -> LoopKernel | None:
        """This loop in compiled code (core.compiled_loop), before its first step, or None."""
        if self.k != 0:
            return None
        rules = (COMPLETE_FRACTION, REST_SPEED_MPS, RELEASE_EVERY, RELEASE_BEHIND)
        return loop_kernel(self.robot, self.plant, self.controller, self._tracker, self.meas,
                           self.t0_s, self.dt_s, rules)  # fmt: skip

    def synced(self, kernel: LoopKernel) -> None:
        """Take the steps, progress and measurement of the kernel that ran this loop."""
        base, d_b, q = kernel.measurement
        self.meas = Measurement(base=np.array(base), d_b=d_b, q=np.array(q))
        self.k, self.progress = kernel.k, kernel.progress
        self._p[:] = np.reshape(kernel.last_positions, (2, 3))

    def _true_pose(self) -> np.ndarray:
        return self.robot.fk(self.plant.base, self.plant.q)

    @property
    def t_s(self) -> float:
        """Time of the next step [s]."""
        return self.t0_s + self.k * self.dt_s

    @property
    def speed_mps(self) -> float:
        """End-effector speed over the last step [m/s] (NaN before two steps)."""
        k = self.k
        if k < 2:
            return float("nan")
        dx, dy, dz = (self._p[(k - 1) & 1] - self._p[k & 1]).tolist()
        return math.sqrt(dx * dx + dy * dy + dz * dz) / self.dt_s

    def done(self) -> bool:
        """The end-effector has completed the path so far and is at rest."""
        return self.progress >= COMPLETE_FRACTION and self.speed_mps < REST_SPEED_MPS

    def trace(self, tail_s: float | None = None) -> ControllerTrace:
        """The rows recorded so far (views: take it when the loop has stopped stepping)."""
        return self._rec.finish(self.name, tail_s)

    def close(self, tail_s: float | None = None) -> StreamedRun:
        """Hand the last rows to the sink (a loop made with one): what the run was."""
        return self._rec.close(tail_s)


def _instants(
    loop: ClosedLoop, plant_settings: PlantSettings, inputs: SimInputs, n_max: int, n_cmd: int
) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """(first step, twists (N, 6), blocked (N, 2): base, arm) BLOCK_ROWS instants at a time;
    the twists are zero from step n_cmd (the session's steps) on."""
    t0 = inputs.window_s[0]
    events = () if plant_settings.ideal else inputs.events
    for a in range(0, n_max, BLOCK_ROWS):
        k_all = np.arange(a, min(a + BLOCK_ROWS, n_max))
        t_all = loop.t0_s + k_all * loop.dt_s  # the instants loop.t_s will take
        t_cmd = t0 + k_all[k_all < n_cmd] * inputs.dt_s  # the command grid's instants
        twists = np.zeros((k_all.size, 6))
        twists[: t_cmd.size] = inputs.commands.sample(t_cmd)
        blocked = np.empty((k_all.size, 2), dtype=bool)
        blocked[:, 0] = _blocked(events, BlockTarget.BASE, t_all)
        blocked[:, 1] = _blocked(events, BlockTarget.ARM, t_all)
        yield a, twists, blocked


def _run(
    loop: ClosedLoop,
    plant_settings: PlantSettings,
    inputs: SimInputs,
    n_max: int,
    on_step: Callable[[int], None] | None,
    compiled: bool = True,
) -> float | None:
    """Step the loop over the session and its tail; the tail's length [s] or None.

    The twists and obstacle flags are taken BLOCK_ROWS instants at a time, so nothing
    per step of the whole run is held. With `compiled`, a built-in controller on an arm
    with a compiled model runs in the compiled loop (core.compiled_loop): the same rows.
    """
    n_cmd = _command_steps(inputs)
    t_end = inputs.window_s[1]
    blocks = _instants(loop, plant_settings, inputs, n_max, n_cmd)
    kernel = loop.kernel() if compiled else None
    if kernel is not None:
        k_done = run_kernel(kernel, loop.plant, loop._rec, blocks, n_cmd, on_step)
        loop.synced(kernel)
        return None if k_done is None else loop.t0_s + k_done * loop.dt_s - t_end
    for a, twists, blocked in blocks:
        flags = blocked.tolist()
        for i in range(twists.shape[0]):
            t = loop.t_s
            loop.step(twists[i], flags[i][0], flags[i][1])
            if on_step is not None:
                on_step(1)
            if a + i >= n_cmd and loop.done():
                return t - t_end
    return None


def _loop(
    controller: str | NamedController,
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    capacity: int,
    sink: TraceSink | None,
) -> ClosedLoop:
    t0 = inputs.window_s[0]
    return ClosedLoop(
        controller, robot, plant_settings, control, inputs.initial, t0, inputs.dt_s, inputs.seed,
        capacity=capacity, sink=sink,
    )  # fmt: skip


def max_steps(inputs: SimInputs) -> int:
    """The most control steps a run of the inputs takes (the session and the longest tail)."""
    return _command_steps(inputs) + math.ceil(inputs.tail_max_s * inputs.rate_hz - 1e-9) + 1


def run_controller(
    controller: str | NamedController,
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    on_step: Callable[[int], None] | None = None,
    compiled: bool = True,
) -> ControllerTrace:
    """Run one controller in closed loop with the plant over the session and its tail.

    After the last command the run goes on until the end-effector has reached
    COMPLETE_FRACTION of the desired path and is at rest (< REST_SPEED_MPS), or
    inputs.tail_max_s has passed. compiled=False steps every controller in Python
    (ClosedLoop.step, the reference the compiled loop is tested against).
    """
    n_max = max_steps(inputs)
    loop = _loop(controller, robot, plant_settings, control, inputs, n_max, None)
    tail_s = _run(loop, plant_settings, inputs, n_max, on_step, compiled)
    return loop.trace(tail_s=tail_s)


def stream_controller(
    controller: str | NamedController,
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    sink: TraceSink,
    on_step: Callable[[int], None] | None = None,
    block_rows: int = BLOCK_ROWS,
    compiled: bool = True,
) -> StreamedRun:
    """run_controller, its rows handed to sink in blocks of block_rows instead of kept.

    The rows are those run_controller's trace holds, in order; memory stays bounded by
    a block whatever the length of the session.
    """
    n_max = max_steps(inputs)
    loop = _loop(controller, robot, plant_settings, control, inputs, block_rows, sink)
    tail_s = _run(loop, plant_settings, inputs, n_max, on_step, compiled)
    return loop.close(tail_s)


def simulate(
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    controllers: Sequence[str | NamedController] = DEFAULT_CONTROLLERS,
    on_step: Callable[[int], None] | None = None,
    compiled: bool = True,
) -> tuple[ControllerTrace, ...]:
    """Run every controller (a built-in's name or a NamedController) on the same inputs
    and plant (same noise seed), in the order given (compiled: see run_controller)."""
    return tuple(
        run_controller(c, robot, plant_settings, control, inputs, on_step, compiled)
        for c in controllers
    )
