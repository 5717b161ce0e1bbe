"""Write a simulated or replayed run as a ROS 2 (CDR) MCAP that Foxglove and PlotJuggler open."""

from __future__ import annotations

import bisect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import MappingProxyType
from typing import IO, TYPE_CHECKING, Protocol

import numpy as np
from mcap_ros2 import __version__ as mcap_ros2_version

from coordtool.atomic import atomic_open
from coordtool.kernels.chunk import merge_parts
from coordtool.logs.joy import JoyMessage, JoyPacker
from coordtool.logs.mcap_records import BulkMcapWriter, message_records
from coordtool.logs.msgdefs import MESSAGE_DEFINITIONS
from coordtool.logs.run_layouts import string_message, twist_layout
from coordtool.logs.run_packer import WORLD_FRAME, RunPacker, RunSteps, RunWindows, log_times
from coordtool.logs.run_topics import (
    DEFAULT_TF_RATE_HZ,
    JOY_TOPIC,
    ROBOT_DESCRIPTION_TOPIC,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    TWIST_TOPIC,
    run_topics,
)
from coordtool.logs.step_records import StepRecords, step_records
from coordtool.logs.tf_packer import TfPacker, static_message

if TYPE_CHECKING:
    from coordtool.core.commands import Commands
    from coordtool.core.kinematics import MobileManipulator

__all__ = ["DEFAULT_TF_RATE_HZ", "WINDOW_STEPS", "WORLD_FRAME", "JoyMessage", "write_trace_log"]

WINDOW_STEPS = 1024  # steps of each source per chunk: ~1.6 MB of messages per controller
_NEVER = 2**63
_LIBRARY = f"coordtool (hand-packed CDR; mcap-ros2-support/{mcap_ros2_version} schemas)"


class _CommandPacker:
    """The operator's twists, and the zero twist at t_end_s, as TWIST_TOPIC records."""

    def __init__(self, commands: Commands, channel: int, t0_ns: int) -> None:
        self.commands, self.channel, self.t0_ns = commands, channel, t0_ns
        self.steps = commands.t_s.size + 1
        self._layout = twist_layout()

    def t_ns(self, a: int, b: int) -> np.ndarray:
        """(b - a,) log times of samples a..b [ns]."""
        t = self.commands.t_s[a:b]
        if b > max(a, self.commands.t_s.size):
            t = np.append(t, self.commands.t_end_s)
        return log_times(t, self.t0_ns)

    def pack(self, a: int, b: int) -> StepRecords:
        """The records of samples a..b."""
        twist = self.commands.rows(a, b)  # made now when the commands are generated
        if b > self.commands.t_s.size:
            twist = np.vstack([twist, np.zeros((1, 6))])
        t = self.t_ns(a, b)
        data = self._layout.pack({"v": twist})
        return step_records(t, [self.channel], [message_records(self.channel, t, data)], [None])


class _Payload:
    """A chunk payload buffer, kept and grown as needed, not a new one (~3 MB) for every
    chunk (fresh pages to fault in, chunk after chunk, where blocks that large are mapped)."""

    def __init__(self) -> None:
        self._buffer = np.empty(0, dtype=np.uint8)

    def take(self, n: int) -> np.ndarray:
        """(n,) uint8 the buffer's first n bytes (what they held before is given up)."""
        if self._buffer.size < n:
            self._buffer = np.empty(n + n // 4, dtype=np.uint8)  # room for longer chunks
        return self._buffer[:n]


def _merge(
    parts: Sequence[tuple[int, StepRecords]], buffer: _Payload
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One chunk's payload: the steps of every part by log time (ties: lower source first).

    Source 0 (the robot description and /tf_static) comes first whatever its time. The
    steps are copied in that order as slices of the parts' records, one slice a step:
    sources whose steps interleave unevenly (/tf at a rate among every step's messages)
    cost no more than even ones.

    Args:
        parts: (source, records), sources increasing.

    Returns:
        payload (buffer's first bytes), and (M,) channel ids, log times [ns] and payload
        offsets of its messages, in payload order.
    """
    records = [p for _, p in parts]
    t = np.concatenate([p.t_ns for p in records])
    # The parts are in source order, so a stable sort by time breaks ties by source and
    # keeps a source's steps in order; on sorted runs it is a merge (timsort).
    head = sum(p.t_ns.size for s, p in parts if s == 0)
    order = np.concatenate(
        [np.argsort(t[:head], kind="stable"), head + np.argsort(t[head:], kind="stable")]
    )
    payload = buffer.take(sum(p.blob.size for p in records))
    ids, times, offsets = merge_parts(
        order,
        [p.blob for p in records],
        [p.step_bytes for p in records],
        [p.t_ns for p in records],
        [p.channel_ids for p in records],
        [p.present.view(np.uint8) for p in records],
        [p.offsets for p in records],
        payload,
    )
    return payload, ids, times, offsets


class _Source(Protocol):
    """Steps (or samples) with log times, packed window by window."""

    @property
    def steps(self) -> int: ...
    def t_ns(self, a: int, b: int) -> np.ndarray: ...
    def pack(self, a: int, b: int) -> StepRecords: ...


def _time_at(source: _Source, i: int) -> int:
    return int(source.t_ns(i, i + 1)[0])


def _window_ends(sources: Sequence[_Source], cursors: list[int], window_steps: int) -> list[int]:
    """Where each source's part of the next chunk ends, from cursors (not all at the end).

    The chunk holds every step before the earliest time at which some source would pass
    window_steps steps, so no source gives more (unless more than that share one time).
    """
    left = [(s, c) for s, c in zip(sources, cursors, strict=True) if c < s.steps]
    first = min(_time_at(s, c) for s, c in left)
    limits = [_time_at(s, c + window_steps) for s, c in left if c + window_steps < s.steps]
    end = max(min(limits, default=_NEVER), first + 1)
    return [
        _first_at(s, c, end, 2 * window_steps + 1) for s, c in zip(sources, cursors, strict=True)
    ]


def _first_at(source: _Source, c: int, end: int, span: int) -> int:
    """The first step from c on whose time is end or later (steps: if none).

    The next span steps' times are searched at once, the rest (if needed) by bisection.
    """
    hi = min(c + span, source.steps)
    if c >= hi:
        return c
    t = source.t_ns(c, hi)
    i = int(np.searchsorted(t, end, side="left"))
    if t[0] < end:
        i = max(i, 1)  # progress even where times decrease (RunPacker refuses those)
    if i < t.size or hi == source.steps:
        return c + i
    return bisect.bisect_left(range(source.steps), end, lo=hi, key=partial(_time_at, source))


@dataclass(frozen=True, slots=True)
class _Extras:
    """What a live recording adds to a run log: the device's Joy messages and metadata."""

    joy: Sequence[JoyMessage] | None
    metadata: Mapping[str, Mapping[str, str]]


def _write(
    f: IO[bytes],
    robot: MobileManipulator,
    runs: Sequence[RunSteps | RunWindows],
    commands: Commands,
    t0_ns: int,
    window_steps: int,
    tf_rate_hz: float,
    extras: _Extras,
) -> None:
    topics = run_topics(tuple(r.controller for r in runs), joy=extras.joy is not None)
    used = {msgtype for _, msgtype in topics}
    writer = BulkMcapWriter(f, profile="ros2", library=_LIBRARY)
    schemas = {
        t: writer.add_schema(t, "ros2msg", text.encode())
        for t, text in MESSAGE_DEFINITIONS.items()
        if t in used
    }
    channels = {
        topic: writer.add_channel(topic, "cdr", schemas[msgtype]) for topic, msgtype in topics
    }
    sources: list[_Source] = [_CommandPacker(commands, channels[TWIST_TOPIC], t0_ns)]
    tf: list[TfPacker] = []
    for r in runs:  # at one time: a controller's step, then its /tf
        packer = RunPacker(robot, r, channels, t0_ns)
        tf.append(TfPacker(robot, packer.run, channels[TF_TOPIC], t0_ns, tf_rate_hz))
        sources += [packer, tf[-1]]
    first = np.array([min([_time_at(s, 0) for s in sources[1:] if s.steps] + [t0_ns])])
    if extras.joy is not None:
        sources.append(JoyPacker(extras.joy, channels[JOY_TOPIC]))
    urdf = np.frombuffer(string_message(robot.urdf_text), dtype=np.uint8)
    once = [
        (channels[ROBOT_DESCRIPTION_TOPIC], urdf),
        (channels[TF_STATIC_TOPIC], static_message(tf, int(first[0]))),
    ]
    records = [message_records(ch, first, data[None]) for ch, data in once]
    parts = [(0, step_records(first, [ch for ch, _ in once], records, [None, None]))]
    cursors = [0] * len(sources)
    buffer = _Payload()
    while any(c < s.steps for s, c in zip(sources, cursors, strict=True)):
        ends = _window_ends(sources, cursors, window_steps)
        for i, (s, a, b) in enumerate(zip(sources, cursors, ends, strict=True)):
            if b > a:
                parts.append((i + 1, s.pack(a, b)))
        chunk = _merge(parts, buffer)
        parts, cursors = [], ends  # the parts' records are in chunk: not held twice
        writer.write_chunk(*chunk)
    for name, values in extras.metadata.items():
        writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})
    writer.finish()


def write_trace_log(
    path: str | Path,
    robot: MobileManipulator,
    runs: Sequence[RunSteps | RunWindows],
    commands: Commands,
    *,
    t0_ns: int = 0,
    window_steps: int = WINDOW_STEPS,
    tf_rate_hz: float = DEFAULT_TF_RATE_HZ,
    joy: Sequence[JoyMessage] | None = None,
    metadata: Mapping[str, Mapping[str, str]] = MappingProxyType({}),
) -> Path:
    """Write a run as a ROS 2 MCAP, atomically (a temp file renamed at the end).

    Topics (logs.run_topics; docs/formats.md): ``/robot_description`` (the URDF) and
    ``/tf_static`` (every controller's fixed transforms), once, first; ``/spacenav/twist``,
    ``/spacenav/joy`` when joy is given (a live recording), and per controller those of
    RunPacker: ``/<controller>/joint_states``, ``/<controller>/odom``,
    ``/<controller>/ee_pose``, ``/<controller>/ee_pose_desired``, and its moving
    transforms on ``/tf`` at most at tf_rate_hz (logs.tf_packer; frames prefixed
    ``<controller>/``); messages in log-time order (at one time: the twist, then the
    controllers in order, each step's messages together, its /tf last).

    Messages are packed as CDR straight from the arrays into fixed layouts, window_steps
    steps of each source at a time, and each window becomes one zstd chunk laid out in
    numpy (BulkMcapWriter), so memory stays bounded by a window, not the run.

    Args:
        path: the .mcap file to write.
        robot: the robot of the run (joint names, mount, link poses, URDF).
        runs: each controller's run (ControllerTrace, LoggedRun, or a RunWindows read
            window by window), in namespace order.
        commands: the operator command stream; the last twist is followed by a zero twist
            at commands.t_end_s, when the operator lets go.
        t0_ns: time [ns] of t = 0; every log time and stamp is t0_ns + t.
        window_steps: steps of each source per chunk.
        tf_rate_hz: the most /tf messages a second per controller (> 0, finite): the
            first step, each step at least 1 / tf_rate_hz after the last published one,
            and the last (logs.tf_packer.published_steps).
        joy: the device's states, in time order (a live recording), None for none.
        metadata: MCAP metadata records to add, name -> string map.

    Returns:
        The path written.

    Raises:
        BadResultError: a run's step times decrease.
        OSError: the file cannot be written.
    """
    path = Path(path)
    with atomic_open(path) as f:
        _write(f, robot, runs, commands, t0_ns, window_steps, tf_rate_hz, _Extras(joy, metadata))
    return path
