"""A recording (from coordtool.logs) -> the same SimInputs simulate builds, plus what it did."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from coordtool.core.commands import BlockEvent, CommandStream, InitialState
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs
from coordtool.core.settings import ControllerSettings
from coordtool.core.trace import ControllerTrace, StreamedRun, TraceSink
from coordtool.errors import BadConfigError, BadLogError, MissingTopicError
from coordtool.logs import DEFAULT_BASE_FRAME, BasePoseSeries, JointSeries, Recording
from coordtool.replay.recorded import (
    MeasuredMotion,
    MotionSource,
    recorded_trace,
    stream_recorded,
)

if TYPE_CHECKING:
    from coordtool.logs.streamed import StreamedRecording

__all__ = [
    "TIME_TOLERANCE_S",
    "CommandFrame",
    "ReplayInputs",
    "ReplaySettings",
    "command_stream",
    "finish_inputs",
    "hold",
    "initial_state",
    "measured_motion",
    "motion_of",
    "replay_inputs",
    "rotated",
    "world_twists",
    "yaw_rotations",
]

# Log times are stored in whole nanoseconds; a sample this close after a control instant
# counts as already there, so a log written on the control grid is read back on it.
TIME_TOLERANCE_S = 1e-6


class CommandFrame(StrEnum):
    """The frame the spaceball's twists are expressed in (ReplaySettings.command_frame).

    AUTO: from the twists' header frame: the robot's base frame (ReplaySettings.base_frame,
    base_link unless named) is BASE, its end-effector frame TOOL, anything else (or no
    header) WORLD.
    WORLD: already world-aligned (coordtool's own logs, the paper's convention).
    BASE: the mobile base frame; rotated into the world by the recorded base heading.
    TOOL: the end-effector frame; rotated by the recorded end-effector orientation.
    Both rotations use the latest measurement at or before each twist (what a real-time
    teleoperation node would have had), the first one before the first measurement.
    """

    AUTO = "auto"
    WORLD = "world"
    BASE = "base"
    TOOL = "tool"


# the choices ReplaySettings.labels may name
_LABELLED = ("command_frame", "odom_topic", "base_frame")


@dataclass(frozen=True, slots=True)
class ReplaySettings:
    """How a recording becomes closed-loop inputs.

    Attributes:
        command_frame: frame of the logged twists.
        scale: factor on every twist (e.g. a spaceball's counts to m/s); > 0.
        rate_hz: control rate; the commands are resampled onto its grid.
        seed: seed of the plant's noise.
        tail_max_s: longest run after the last command [s].
        base_frame: the robot's base frame, as the log names it (logs.ReadOptions'
            tf_base_frame, e.g. ``perceptive/base_link``): twists whose header names it
            are in BASE under AUTO; the frame a missing base pose is sought in.
        labels: (name, text) pairs: how messages name the choices ``command_frame``,
            ``odom_topic`` and ``base_frame`` (logs.ReadOptions), where not by these
            names, e.g. the command line's flags.
    """

    command_frame: CommandFrame = CommandFrame.AUTO
    scale: float = 1.0
    rate_hz: float = 100.0
    seed: int = 0
    tail_max_s: float = 20.0
    base_frame: str = DEFAULT_BASE_FRAME
    labels: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise BadConfigError(f"scale {self.scale}: expected a positive number")
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise BadConfigError(f"rate_hz {self.rate_hz}: expected a positive number of Hz")
        if self.seed < 0:
            raise BadConfigError(f"seed {self.seed}: expected a non-negative integer")
        for name, _ in self.labels:
            if name not in _LABELLED:
                raise BadConfigError(f"labels: {name!r}; expected one of {', '.join(_LABELLED)}")
        if not self.base_frame.strip("/").strip():  # "" would take unstamped twists for BASE
            raise BadConfigError(
                f"{self.label('base_frame')} {self.base_frame!r}: expected a frame name such "
                f"as {DEFAULT_BASE_FRAME}"
            )

    def label(self, name: str) -> str:
        """How messages name the choice ``name`` (one of _LABELLED): its label, else name."""
        return dict(self.labels).get(name, name)


@dataclass(frozen=True, slots=True)
class ReplayInputs:
    """A recording turned into a run's inputs.

    Attributes:
        inputs: what simulate would build: commands on the control grid, initial state.
        motion: the measured joints and base pose, when the log holds both.
        notes: what was assumed or chosen, one phrase each, for the CLI to print.
    """

    inputs: SimInputs
    motion: MotionSource | None
    notes: tuple[str, ...]

    def recorded(
        self, robot: MobileManipulator, control: ControllerSettings
    ) -> ControllerTrace | None:
        """What the real robot did, on the control grid, with the errors of a controller."""
        if self.motion is None:
            return None
        return recorded_trace(robot, control, self.inputs, self.motion)

    def stream_recorded(
        self, robot: MobileManipulator, control: ControllerSettings, sink: TraceSink
    ) -> StreamedRun | None:
        """recorded(), its rows handed to sink block by block instead of kept."""
        if self.motion is None:
            return None
        return stream_recorded(robot, control, self.inputs, self.motion, sink)


def hold(t_samples_s: np.ndarray, t_query_s: np.ndarray) -> np.ndarray:
    """Index (M,) of the latest sample at or before each query time (0 before the first).

    Args:
        t_samples_s: (N,) non-decreasing sample times [s].
        t_query_s: (M,) query times [s].
    """
    idx = np.searchsorted(t_samples_s, t_query_s + TIME_TOLERANCE_S, side="right") - 1
    return np.clip(idx, 0, None)


def yaw_rotations(theta_rad: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about world z."""
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    R = np.zeros((theta_rad.size, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


def _base_rotations(
    rec: Recording, robot: MobileManipulator, t_s: np.ndarray, settings: ReplaySettings
) -> np.ndarray:
    if rec.base is None:
        frame, odom, base = map(settings.label, ("command_frame", "odom_topic", "base_frame"))
        raise MissingTopicError(
            f"{rec.path}: {frame} base needs the base pose; the log has no odometry "
            f"or /tf to {settings.base_frame} (choose a topic with {odom}, or the base's "
            f"frame with {base})"
        )
    del robot
    return yaw_rotations(rec.base.theta_rad[hold(rec.base.t_s, t_s)])


def _tool_rotations(
    rec: Recording, robot: MobileManipulator, t_s: np.ndarray, settings: ReplaySettings
) -> np.ndarray:
    if rec.ee_pose is not None:
        return rec.ee_pose.T[hold(rec.ee_pose.t_s, t_s), :3, :3]
    motion = measured_motion(rec)
    if motion is None:
        frame = settings.label("command_frame")
        raise MissingTopicError(
            f"{rec.path}: {frame} tool needs the end-effector orientation; the log has "
            "no PoseStamped end-effector pose and not both joint states and a base pose"
        )
    k = hold(motion.t_s, t_s)
    return np.stack([robot.fk(motion.base[i], motion.q[i])[:3, :3] for i in k])


_ROTATIONS: Mapping[
    CommandFrame,
    Callable[[Recording, MobileManipulator, np.ndarray, ReplaySettings], np.ndarray],
] = MappingProxyType({CommandFrame.BASE: _base_rotations, CommandFrame.TOOL: _tool_rotations})


def command_frame(
    rec: Recording | StreamedRecording, robot: MobileManipulator, settings: ReplaySettings
) -> CommandFrame:
    """The frame of the logged twists: settings.command_frame, or (AUTO) their header's."""
    if settings.command_frame is not CommandFrame.AUTO:
        return settings.command_frame
    frame_id = rec.commands.frame_id.lstrip("/")
    named = {
        settings.base_frame.lstrip("/"): CommandFrame.BASE,
        robot.config.ee_frame: CommandFrame.TOOL,
    }
    return named.get(frame_id, CommandFrame.WORLD)


def world_twists(rec: Recording, robot: MobileManipulator, settings: ReplaySettings) -> np.ndarray:
    """(N, 6) the logged twists, scaled and world-aligned (at the end-effector point).

    In settings' command frame and scale; messages name the choices by settings.labels.
    """
    frame = command_frame(rec, robot, settings)
    twist = rec.commands.twist * settings.scale
    if frame is CommandFrame.WORLD:
        return twist
    return rotated(_ROTATIONS[frame](rec, robot, rec.commands.t_s, settings), twist)


def rotated(R: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """(N, 6) twists (N, 6) with both halves rotated by R (N, 3, 3)."""
    return np.concatenate(
        [np.einsum("nij,nj->ni", R, twist[:, :3]), np.einsum("nij,nj->ni", R, twist[:, 3:])],
        axis=1,
    )


def command_stream(
    rec: Recording | StreamedRecording, t_s: np.ndarray, twist: np.ndarray, rate_hz: float
) -> CommandStream:
    """The commands zero-order held onto the control grid t0 + k / rate_hz.

    The session runs from the first command message to the last: the last message
    starts the operator's release (in coordtool's own logs it is the zero twist at the
    end of the session), so it is not held.

    Args:
        rec: the recording (for errors).
        t_s: (N,) message times [s]; twist: (N, 6) world-aligned twists.
        rate_hz: control rate.
    """
    t0, t1 = float(t_s[0]), float(t_s[-1])
    if not t1 > t0:
        raise BadLogError(
            f"{rec.path}: {rec.commands.topic}: {t_s.size} command message(s) spanning no "
            "time; expected an operator session (at least two messages at different times)"
        )
    n = max(1, math.ceil((t1 - t0) * rate_hz - 1e-9))
    grid = t0 + np.arange(n) * (1.0 / rate_hz)
    return CommandStream(grid, twist[hold(t_s, grid)], t_end_s=t1)  # indexing copies


def measured_motion(rec: Recording) -> MeasuredMotion | None:
    """Measured arm joints and base pose on the joint states' times, when the log has both."""
    if rec.arm is None or rec.base is None or not rec.arm.t_s.size or not rec.base.t_s.size:
        return None
    return motion_of(rec.arm, rec.base, rec.wheels)


def motion_of(
    arm: JointSeries, base_pose: BasePoseSeries, wheels: JointSeries | None
) -> MeasuredMotion:
    """The arm's samples with the base pose and wheel speeds interpolated at their times.

    Each value depends only on the samples around its time, so a window of the series
    (replay.streamed) gives the numbers the whole series give.
    """
    t, b = arm.t_s, base_pose
    base = np.column_stack([np.interp(t, b.t_s, v) for v in (b.x_m, b.y_m, b.theta_rad)])
    u = np.zeros((t.size, 2 + arm.q.shape[1]))
    u[:, 2:] = arm.qd
    if wheels is not None and wheels.t_s.size:
        for j in range(2):
            u[:, j] = np.interp(t, wheels.t_s, wheels.qd[:, j])
    return MeasuredMotion(t_s=t, q=arm.q, base=base, u=np.nan_to_num(u))


def initial_state(
    rec: Recording, robot: MobileManipulator, t_start_s: float
) -> tuple[InitialState, tuple[str, ...]]:
    """The measured state when the session starts (latest sample at or before it).

    Falls back to the robot's home posture and the world origin, with a note each.
    """
    notes = []
    if rec.arm is not None and rec.arm.t_s.size:
        q = rec.arm.q[hold(rec.arm.t_s, np.array([t_start_s]))[0]].astype(float)
    else:
        q = np.asarray(robot.home, float).copy()
        notes.append("initial joints: none in the log; starting from the robot's home posture")
    if rec.base is not None and rec.base.t_s.size:
        i = hold(rec.base.t_s, np.array([t_start_s]))[0]
        base = np.array([rec.base.x_m[i], rec.base.y_m[i], rec.base.theta_rad[i]], float)
    else:
        base = np.zeros(3)
        notes.append("initial base pose: none in the log; starting at the world origin")
    return InitialState(base, q), tuple(notes)


def replay_inputs(
    rec: Recording,
    robot: MobileManipulator,
    settings: ReplaySettings,
    events: tuple[BlockEvent, ...] = (),
) -> ReplayInputs:
    """The closed-loop inputs of a recording; times are those of the recording [s].

    Args:
        rec: the recording; its times count from its earliest kept message.
        robot: the robot replayed (its joint count must match the log's).
        settings: command frame, scale, rate, seed.
        events: obstacles, in the recording's time [s].
    """
    twist = world_twists(rec, robot, settings)
    commands = command_stream(rec, rec.commands.t_s, twist, settings.rate_hz)
    initial, notes = initial_state(rec, robot, commands.t_start_s)
    return finish_inputs(
        rec, robot, settings, events, commands, initial, notes, measured_motion(rec)
    )


def finish_inputs(
    rec: Recording | StreamedRecording,
    robot: MobileManipulator,
    settings: ReplaySettings,
    events: tuple[BlockEvent, ...],
    commands: CommandStream,
    initial: InitialState,
    notes: tuple[str, ...],
    motion: MotionSource | None,
) -> ReplayInputs:
    """replay_inputs from its parts: the notes on the command frame and the recorded entry."""
    frame = command_frame(rec, robot, settings)
    if settings.command_frame is CommandFrame.AUTO:
        said = f"frame_id {rec.commands.frame_id!r}" if rec.commands.frame_id else "no frame_id"
        notes += (
            f"commands: in the {frame.value} frame ({said} on {rec.commands.topic}; "
            f"choose with {settings.label('command_frame')})",
        )
    if motion is None:
        lacks = [
            what
            for what, s in (("arm joint states", rec.arm), ("a base pose", rec.base))
            if s is None
        ]
        notes += (
            f"recorded: no recorded entry, as the log lacks {' and '.join(lacks)} "
            "(the notes above say what it holds instead)",
        )
    inputs = SimInputs(
        scenario=f"replay:{rec.path.name}",
        source=str(rec.path),
        commands=commands,
        initial=initial,
        events=events,
        rate_hz=settings.rate_hz,
        tail_max_s=settings.tail_max_s,
        seed=settings.seed,
    )
    return ReplayInputs(inputs, motion, (*rec.notes, *notes))
