"""The closed loop: operator commands + controller + plant -> one trace per controller."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from coordtool.core.commands import BlockEvent, BlockTarget, CommandStream, InitialState
from coordtool.core.contour import PathTracker
from coordtool.core.control import DEFAULT_CONTROLLERS, NamedController, named
from coordtool.core.control.base import RELEASE_BEHIND
from coordtool.core.control.reference import DesiredPath
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.plant import Plant
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.trace import ControllerTrace, TraceRecorder
from coordtool.errors import BadConfigError

__all__ = [
    "COMPLETE_FRACTION",
    "REST_SPEED_MPS",
    "ClosedLoop",
    "SimInputs",
    "run_controller",
    "simulate",
]

COMPLETE_FRACTION = 0.999
REST_SPEED_MPS = 1e-3
_RELEASE_EVERY = 64  # steps between releases of path nodes no window reaches


@dataclass(frozen=True, slots=True)
class SimInputs:
    """Everything a closed-loop run needs besides the robot and settings.

    Attributes:
        scenario: name for the results; source: where the inputs came from.
        commands: the operator's command stream.
        initial: the robot's initial base pose and joints.
        events: obstacles.
        rate_hz: control rate; tail_max_s: longest run after the last command.
        seed: seed of the plant's noise (the same for every controller).
    """

    scenario: str
    source: str
    commands: CommandStream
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


def _command_grid(inputs: SimInputs) -> tuple[np.ndarray, np.ndarray]:
    """Control instants during the session (M,) and the twists held at them (M, 6)."""
    t0, t1 = inputs.window_s
    n = max(1, math.ceil((t1 - t0) * inputs.rate_hz - 1e-9))
    t = t0 + np.arange(n) * inputs.dt_s
    return t, inputs.commands.sample(t)


def _blocked(events: Sequence[BlockEvent], target: BlockTarget, t_s: np.ndarray) -> list[bool]:
    """Whether the target is blocked at each of the instants t_s (N,)."""
    flags = np.zeros(t_s.size, dtype=bool)
    for e in events:
        if e.target is target:
            flags |= e.active_at(t_s)
    return flags.tolist()


class ClosedLoop:
    """One controller driving the plant, one operator command at a time.

    The same loop serves a known command stream (simulate, replay) and a live one
    (record): nothing is used before it has been commanded. Each `step` records one row.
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
        self._rec = TraceRecorder(capacity, robot.n_joints)
        self.progress = 0.0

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
        if self.k % _RELEASE_EVERY == 0:  # the path far behind the tracker is not used again
            self.controller.release_before(tracker.k - RELEASE_BEHIND)
        length = self.path.length
        self.progress = 1.0 if length <= 0.0 else min(1.0, s_ee / length)
        rec = self._rec
        row = rec.record_pose(
            t, T, out.p_ref, out.R_ref, contour, lag, s_d, out.s_star, out.s_a, out.s_b
        )
        rec.record(out.u, self.meas.base, self.meas.q, blocked_base, blocked_arm, self.progress)
        self.plant.step(out.u, blocked_base, blocked_arm)
        self.meas = self.plant.measure()
        self.k += 1
        return row

    def _true_pose(self) -> np.ndarray:
        return self.robot.fk(self.plant.base, self.plant.q)

    @property
    def t_s(self) -> float:
        """Time of the next step [s]."""
        return self.t0_s + self.k * self.dt_s

    @property
    def speed_mps(self) -> float:
        """End-effector speed over the last step [m/s] (NaN before two steps)."""
        n = self._rec.n
        if n < 2:
            return float("nan")
        dx, dy, dz = (self._rec.f[n - 1, 1:4] - self._rec.f[n - 2, 1:4]).tolist()
        return math.sqrt(dx * dx + dy * dy + dz * dz) / self.dt_s

    def done(self) -> bool:
        """The end-effector has completed the path so far and is at rest."""
        return self.progress >= COMPLETE_FRACTION and self.speed_mps < REST_SPEED_MPS

    def trace(self, tail_s: float | None = None) -> ControllerTrace:
        """The rows recorded so far (views: take it when the loop has stopped stepping)."""
        return self._rec.finish(self.name, tail_s)


def run_controller(
    controller: str | NamedController,
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    on_step: Callable[[int], None] | None = None,
) -> ControllerTrace:
    """Run one controller in closed loop with the plant over the session and its tail.

    After the last command the run goes on until the end-effector has reached
    COMPLETE_FRACTION of the desired path and is at rest (< REST_SPEED_MPS), or
    inputs.tail_max_s has passed.
    """
    t_grid, twists = _command_grid(inputs)
    n_cmd = t_grid.size
    n_max = n_cmd + math.ceil(inputs.tail_max_s * inputs.rate_hz - 1e-9) + 1
    t_end = inputs.window_s[1]
    loop = ClosedLoop(
        controller,
        robot,
        plant_settings,
        control,
        inputs.initial,
        float(t_grid[0]),
        inputs.dt_s,
        inputs.seed,
        capacity=n_max,
    )
    events = () if plant_settings.ideal else inputs.events
    t_all = loop.t0_s + np.arange(n_max) * loop.dt_s  # the instants loop.t_s will take
    blocked_base = _blocked(events, BlockTarget.BASE, t_all)
    blocked_arm = _blocked(events, BlockTarget.ARM, t_all)
    zero = np.zeros(6)
    for k in range(n_max):
        t = loop.t_s
        loop.step(twists[k] if k < n_cmd else zero, blocked_base[k], blocked_arm[k])
        if on_step is not None:
            on_step(1)
        if k >= n_cmd and loop.done():
            return loop.trace(tail_s=t - t_end)
    return loop.trace(tail_s=None)


def simulate(
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    controllers: Sequence[str | NamedController] = DEFAULT_CONTROLLERS,
    on_step: Callable[[int], None] | None = None,
) -> tuple[ControllerTrace, ...]:
    """Run every controller (a built-in's name or a NamedController) on the same inputs
    and plant (same noise seed), in the order given."""
    return tuple(
        run_controller(c, robot, plant_settings, control, inputs, on_step) for c in controllers
    )
