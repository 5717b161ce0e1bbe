"""Benchmark: coordtool's JointState reading against rosbags' own read-and-deserialize loop."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mcap_ros2.writer import Writer
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore

from coordtool.atomic import atomic_open
from coordtool.errors import BadLogError
from coordtool.logs.reader import read_joint_states
from coordtool.logs.rosmsg import header, message_definition
from coordtool.logs.source import DEFAULT_TYPESTORE, open_log
from coordtool.logs.topics import Role, select_topic

__all__ = ["JointReadRates", "make_joint_state_log", "measure_joint_state_read_rate"]


@dataclass(frozen=True, slots=True)
class JointReadRates:
    """Messages per second of both readers over the same file, best of several rounds.

    Attributes:
        path: the log read.
        topic: the JointState topic read.
        messages: JointState messages in the topic.
        coordtool_msgs_per_s: read_joint_states (decode, match names, fill arrays, check).
        rosbags_msgs_per_s: rosbags' AnyReader.messages + deserialize, nothing kept.
    """

    path: Path
    topic: str
    messages: int
    coordtool_msgs_per_s: float
    rosbags_msgs_per_s: float

    @property
    def ratio(self) -> float:
        """coordtool's rate over rosbags' (the target is at least 0.75)."""
        return self.coordtool_msgs_per_s / self.rosbags_msgs_per_s


def _rosbags_loop(path: Path, topic: str) -> int:
    """The reference: what a rosbags user writes to read every message of a topic."""
    n = 0
    with AnyReader([path], default_typestore=get_typestore(DEFAULT_TYPESTORE)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        for conn, _, raw in reader.messages(connections=conns):
            reader.deserialize(raw, conn.msgtype)
            n += 1
    return n


def _best_time(fn: Callable[[], object], rounds: int) -> float:
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure_joint_state_read_rate(
    path: str | Path, topic: str | None = None, rounds: int = 5
) -> JointReadRates:
    """Time both readers side by side, alternating rounds, and return both rates.

    Args:
        path: a log with a JointState topic.
        topic: the topic; chosen by usual names when None.
        rounds: rounds per reader; the best of each counts (least disturbed by other load).

    Raises:
        BadLogError: the log is damaged or its JointState topic is empty.
        MissingTopicError: no JointState topic, or several.
    """
    path = Path(path)
    with open_log(path) as log:
        name = select_topic(Role.JOINTS, log.topics, topic).require(log.path)
        names: tuple[str, ...] = ()
        for _, _, msg in log.messages([name]):
            names = tuple(msg.name)  # type: ignore[attr-defined]
            break
    if not names:
        raise BadLogError(f"{path}: {name}: no JointState message with joint names to time")
    messages = _rosbags_loop(path, name)  # also warms the file cache for both
    t_ours = t_ref = float("inf")
    for _ in range(rounds):
        t_ours = min(t_ours, _best_time(lambda: read_joint_states(path, names, name), 1))
        t_ref = min(t_ref, _best_time(lambda: _rosbags_loop(path, name), 1))
    return JointReadRates(path, name, messages, messages / t_ours, messages / t_ref)


def make_joint_state_log(path: str | Path, messages: int = 20_000, rate_hz: float = 500.0) -> Path:
    """Write a JointState-only ROS 2 MCAP (arm and wheel joints of msu) to benchmark on.

    Args:
        path: the .mcap file to write (atomically).
        messages: number of messages on ``/joint_states``.
        rate_hz: message rate [Hz].
    """
    path = Path(path)
    names = [f"arm_joint_{i}" for i in range(1, 8)] + ["left_wheel_joint", "right_wheel_joint"]
    rng = np.random.default_rng(0)
    q = np.cumsum(rng.normal(0.0, 1e-3, (messages, len(names))), axis=0)
    with atomic_open(path) as f:
        writer = Writer(f)
        msgtype = "sensor_msgs/msg/JointState"
        schema = writer.register_msgdef(msgtype, message_definition(msgtype))
        for k in range(messages):
            t_ns = 1_000_000_000 + round(k * 1e9 / rate_hz)
            msg = {
                "header": header(t_ns, ""),
                "name": names,
                "position": q[k].tolist(),
                "velocity": (q[k] * 0.5).tolist(),
                "effort": [],
            }
            writer.write_message("/joint_states", schema, msg, log_time=t_ns)
        writer.finish()
    return path
