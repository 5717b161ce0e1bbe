"""Replay inputs from a log read in bounded memory (logs.open_recording): the same numbers.

The commands, the initial state and the notes are those replay_inputs makes of the
whole Recording; the measured motion of the recorded entry is read back from the
recording's files a window at a time (StreamedMotion), when the entry needs it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coordtool.core.commands import BlockEvent
from coordtool.core.kinematics import MobileManipulator
from coordtool.logs import Recording
from coordtool.logs.streamed import BaseFile, JointFile, StreamedRecording
from coordtool.replay.inputs import (
    CommandFrame,
    ReplayInputs,
    ReplaySettings,
    command_frame,
    command_stream,
    finish_inputs,
    hold,
    initial_state,
    motion_of,
    rotated,
    yaw_rotations,
)
from coordtool.replay.recorded import MeasuredMotion

__all__ = ["StreamedMotion", "needs_whole", "streamed_inputs"]


def _window(t_s: np.ndarray, t_lo_s: float, t_hi_s: float) -> tuple[int, int]:
    """Index range of the samples in [t_lo_s, t_hi_s] and the nearest one beyond each end."""
    a = int(np.searchsorted(t_s, t_lo_s, side="left")) - 1
    b = int(np.searchsorted(t_s, t_hi_s, side="right")) + 1
    return max(a, 0), min(b, t_s.size)


@dataclass(frozen=True, slots=True)
class StreamedMotion:
    """MeasuredMotion of a StreamedRecording, a window at a time (replay.recorded.MotionSource).

    Attributes:
        arm, base, wheels: the recording's series (wheels None when it has none).
    """

    arm: JointFile
    base: BaseFile
    wheels: JointFile | None

    @property
    def t_s(self) -> np.ndarray:
        """(N,) the arm's sample times [s]: the motion's."""
        return self.arm.t_s

    def around(self, t_lo_s: float, t_hi_s: float) -> MeasuredMotion:
        """measured_motion's samples for the window: interpolated there, the same numbers."""
        arm = self.arm.block(*_window(self.arm.t_s, t_lo_s, t_hi_s))
        t_lo, t_hi = float(arm.t_s[0]), float(arm.t_s[-1])
        base = self.base.block(*_window(self.base.t_s, t_lo, t_hi))
        wheels = None
        if self.wheels is not None and self.wheels.t_s.size:
            wheels = self.wheels.block(*_window(self.wheels.t_s, t_lo, t_hi))
        return motion_of(arm, base, wheels)


def needs_whole(rec: StreamedRecording, robot: MobileManipulator, settings: ReplaySettings) -> bool:
    """Whether the replay takes the whole Recording (rec.load()) rather than streaming.

    Twists in the tool frame without a logged end-effector pose need the forward
    kinematics of the whole measured motion; a log without a base pose, the wheels or the
    whole Recording's errors. (Identification and the base pose from the wheels are
    known from the options alone: the caller reads those logs whole at once.)
    """
    tool = command_frame(rec, robot, settings) is CommandFrame.TOOL and rec.ee_pose is None
    return tool or rec.base is None or not rec.base.t_s.size


def _world_twists(
    rec: StreamedRecording, robot: MobileManipulator, settings: ReplaySettings
) -> np.ndarray:
    """replay.inputs.world_twists for a log with a base pose (and a tool pose if in TOOL)."""
    frame = command_frame(rec, robot, settings)
    scale = settings.scale
    twist = rec.commands.twist if scale == 1.0 else rec.commands.twist * scale  # x * 1.0 is x
    t_s = rec.commands.t_s
    if frame is CommandFrame.BASE and rec.base is not None:
        theta = rec.base.rows.take(hold(rec.base.t_s, t_s))[:, 2]
        return rotated(yaw_rotations(theta), twist)
    if frame is CommandFrame.TOOL and rec.ee_pose is not None:
        T = rec.ee_pose.rows.take(hold(rec.ee_pose.t_s, t_s)).reshape(-1, 4, 4)
        return rotated(T[:, :3, :3], twist)
    return twist


def streamed_inputs(
    rec: StreamedRecording,
    robot: MobileManipulator,
    settings: ReplaySettings,
    events: tuple[BlockEvent, ...] = (),
) -> ReplayInputs:
    """replay_inputs of rec.load(), reading rec's files a window at a time.

    Only for a recording needs_whole refuses; the motion is valid while rec's files are.
    """
    assert rec.base is not None
    twist = _world_twists(rec, robot, settings)
    commands = command_stream(rec, rec.commands.t_s, twist, settings.rate_hz)
    # the samples at the session's start are all initial_state takes
    start = np.array([commands.t_start_s])
    arm = motion = None
    if rec.arm is not None and rec.arm.t_s.size:
        i = int(hold(rec.arm.t_s, start)[0])
        arm = rec.arm.block(i, i + 1)
        motion = StreamedMotion(rec.arm, rec.base, rec.wheels)
    k = int(hold(rec.base.t_s, start)[0])
    light = Recording(
        rec.path, rec.format, rec.t0_ns, rec.commands, arm, None, rec.base.block(k, k + 1),
        None, rec.notes,
    )  # fmt: skip
    initial, notes = initial_state(light, robot, commands.t_start_s)
    return finish_inputs(rec, robot, settings, events, commands, initial, notes, motion)
