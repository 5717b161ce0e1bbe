"""The closed loop: operator commands + controller + plant -> one trace per controller."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coordtool.analysis.contour import PathTracker
from coordtool.commands import BlockEvent, BlockTarget, CommandStream, InitialState
from coordtool.config import ControllerSettings, PlantSettings
from coordtool.control import CONTROLLERS
from coordtool.control.reference import DesiredPath, arc_length_rate
from coordtool.errors import BadConfigError
from coordtool.kinematics import MobileManipulator, rpy_from_rotation
from coordtool.plant import Plant
from coordtool.trace import ControllerTrace, TraceRecorder

__all__ = ["COMPLETE_FRACTION", "REST_SPEED_MPS", "SimInputs", "desired_path", "run_controller", "simulate"]

COMPLETE_FRACTION = 0.999
REST_SPEED_MPS = 1e-3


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
            raise BadConfigError(f"--rate {self.rate_hz}: expected a positive number of Hz")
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


def desired_path(robot: MobileManipulator, inputs: SimInputs, rho_m: float) -> DesiredPath:
    """The whole desired path of a session, for the metrics (controllers build their own)."""
    _, twists = _command_grid(inputs)
    path = DesiredPath(robot.fk(inputs.initial.base, inputs.initial.q), inputs.window_s[0], rho_m)
    for twist in twists:
        path.advance(twist, inputs.dt_s)
    return path


def _blocked(events: Sequence[BlockEvent], target: BlockTarget, t_s: float) -> bool:
    return any(e.target is target and e.active(t_s) for e in events)


def run_controller(
    name: str,
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    path: DesiredPath,
    on_step: Callable[[int], None] | None = None,
) -> ControllerTrace:
    """Run one controller in closed loop with the plant over the session and its tail.

    After the last command the run goes on until the end-effector has reached
    COMPLETE_FRACTION of the desired path and is at rest (< REST_SPEED_MPS), or
    inputs.tail_max_s has passed.
    """
    try:
        cls = CONTROLLERS[name]
    except KeyError as err:
        raise BadConfigError(
            f"controller {name!r}: unknown; expected one of {', '.join(CONTROLLERS)}"
        ) from err
    dt = inputs.dt_s
    t_grid, twists = _command_grid(inputs)
    n_cmd = t_grid.size
    n_max = n_cmd + math.ceil(inputs.tail_max_s * inputs.rate_hz - 1e-9) + 1
    t0 = float(t_grid[0])
    t_end = inputs.window_s[1]
    s_d = np.concatenate(([0.0], np.cumsum([arc_length_rate(w, control.rho_m) * dt for w in twists])))
    length = float(s_d[-1])

    plant = Plant(robot, plant_settings, inputs.initial.base, inputs.initial.q, dt, inputs.seed)
    meas = plant.measure()
    ctrl = cls(robot, control, meas, t0)
    tracker = PathTracker(path)
    rec = TraceRecorder(n_max, robot.n_joints)
    events = () if plant_settings.ideal else inputs.events
    zero = np.zeros(6)
    p_prev = None
    tail_s: float | None = None
    for k in range(n_max):
        t = t0 + k * dt
        twist = twists[k] if k < n_cmd else zero
        b_base = _blocked(events, BlockTarget.BASE, t)
        b_arm = _blocked(events, BlockTarget.ARM, t)
        out = ctrl.step(twist, meas, dt)

        T = robot.fk(plant.base, plant.q)
        p, R = T[:3, 3], T[:3, :3]
        contour, s_ee, lag = tracker.update(p, R, t)
        progress = 1.0 if length <= 0.0 else min(1.0, s_ee / length)
        row = rec.f[k]
        row[0] = t
        row[1:4] = p
        row[4:7] = rpy_from_rotation(R)
        row[7:10] = out.p_ref
        row[10:13] = rpy_from_rotation(out.R_ref)
        row[13] = np.linalg.norm(out.p_ref - p)
        row[14] = (row[12] - row[6] + np.pi) % (2 * np.pi) - np.pi
        row[15] = np.linalg.norm(pin.log3(out.R_ref @ R.T))
        row[16], row[17] = contour, lag
        row[18] = s_d[min(k, n_cmd)]
        row[19], row[20], row[21] = out.s_star, out.s_a, out.s_b
        rec.u[k] = out.u
        rec.base[k] = meas.base
        rec.q[k] = meas.q
        rec.blocked[k] = (b_base, b_arm)
        rec.progress[k] = progress
        rec.n = k + 1
        if on_step is not None:
            on_step(1)
        if k >= n_cmd and p_prev is not None and progress >= COMPLETE_FRACTION and (
            np.linalg.norm(p - p_prev) / dt < REST_SPEED_MPS
        ):
            tail_s = t - t_end
            break
        p_prev = p
        plant.step(out.u, b_base, b_arm)
        meas = plant.measure()
    return rec.finish(name, tail_s)


def simulate(
    robot: MobileManipulator,
    plant_settings: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    controllers: Sequence[str] = ("traditional", "perceptive"),
    on_step: Callable[[int], None] | None = None,
) -> tuple[ControllerTrace, ...]:
    """Run every named controller on the same inputs and plant (same noise seed)."""
    path = desired_path(robot, inputs, control.rho_m)
    return tuple(
        run_controller(name, robot, plant_settings, control, inputs, path, on_step)
        for name in controllers
    )
