"""Per-role sinks that turn decoded ROS messages into rows of numpy buffers."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from coordtool.errors import BadLogError
from coordtool.logs.buffers import RowBuffer
from coordtool.logs.rawjoints import decode_names, parse_cdr, parse_ros1
from coordtool.logs.timing import TopicTime, sample_times
from coordtool.logs.topics import (
    JOY,
    ODOMETRY,
    TF1,
    TF2,
    TWIST,
    TWIST_STAMPED,
)
from coordtool.logs.validate import check_finite, check_times

__all__ = ["BaseSink", "JointSink", "JoyScale", "PoseSink", "Sink", "TwistSink", "pose_matrix"]

# rosbags builds message classes at run time, so messages are typed Any here and nowhere
# else: every sink turns them into numpy rows at once.
Msg = Any
_NS = 1_000_000_000


class Sink(Protocol):
    """Collects the samples of one topic while the log streams past."""

    topic: str
    messages: int  # messages pushed, whether or not they gave a sample
    stamped: bool  # whether its messages have a header stamp

    def stamps(self) -> tuple[np.ndarray, ...]:
        """(N_i,) header stamps [ns] of each series it collects (0 where unset)."""

    def log_times(self) -> tuple[np.ndarray, ...]:
        """(N_i,) log times [ns] of each series it collects."""

    def push(self, msg: Msg, log_ns: int) -> None:
        """Take one decoded message logged at log_ns."""

    def __len__(self) -> int:
        """Number of samples kept."""


def _stamp(header: Msg) -> int:
    """Header stamp [ns] (0 when unset); which time a sample takes is decided per topic."""
    return int(header.stamp.sec * _NS + header.stamp.nanosec)


def _timed(
    source: Path, topic: str, buf: RowBuffer, time: TopicTime
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) validated times [ns] and (K, width) rows kept under the topic's time rule."""
    keep, t_ns = sample_times(buf.times(), buf.log_times(), time)
    rows = buf.values()[keep] if not keep.all() else buf.values()
    check_times(source, topic, t_ns)
    return t_ns, rows


def _yaw(q: Msg) -> float:
    """Yaw [rad] of a geometry_msgs/Quaternion (z-y-x Euler convention)."""
    return float(np.arctan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)))


def pose_matrix(position: Msg, q: Msg) -> np.ndarray:
    """(4, 4) homogeneous matrix of a geometry_msgs position and quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    n = x * x + y * y + z * z + w * w
    s = 2.0 / n if n > 0 else 0.0
    T = np.eye(4)
    T[:3, :3] = [
        [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
        [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
        [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
    ]
    T[:3, 3] = position.x, position.y, position.z
    if n == 0 or not np.isfinite(n):
        T[:3, :3] = np.nan  # a zero or NaN quaternion is no rotation; flagged by check_finite
    return T


@dataclass(frozen=True, slots=True)
class JoyScale:
    """Scale from spacenav Joy axes (-1..1) to a twist.

    Attributes:
        linear_mps: m/s per unit of axes 0-2.
        angular_rad_s: rad/s per unit of axes 3-5.
    """

    linear_mps: float = 0.1
    angular_rad_s: float = 0.3


_TWIST_FIELDS = ("linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z")


def _twist_row(tw: Msg, row: np.ndarray) -> None:
    row[:] = tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z


class TwistSink:
    """Operator twists from Twist, TwistStamped or spacenav Joy messages."""

    def __init__(
        self,
        source: Path,
        topic: str,
        *,
        msgtype: str,
        joy_scale: JoyScale,
        capacity: int,
    ) -> None:
        self.source, self.topic = source, topic
        self.stamped = msgtype != TWIST
        self.buffer = RowBuffer(6, capacity)
        self.frame_id = ""
        self._scale = np.repeat([joy_scale.linear_mps, joy_scale.angular_rad_s], 3)
        self._decode = _TWIST_DECODERS[msgtype]
        self.messages = 0

    def __len__(self) -> int:
        return len(self.buffer)

    def push(self, msg: Msg, log_ns: int) -> None:
        self._decode(self, msg, log_ns)
        self.messages += 1

    def _twist(self, msg: Msg, log_ns: int) -> None:
        _twist_row(msg, self.buffer.next_row(0, log_ns))

    def _twist_stamped(self, msg: Msg, log_ns: int) -> None:
        self.frame_id = self.frame_id or msg.header.frame_id
        _twist_row(msg.twist, self.buffer.next_row(_stamp(msg.header), log_ns))

    def _joy(self, msg: Msg, log_ns: int) -> None:
        axes = np.asarray(msg.axes, dtype=float)
        if axes.size < 6:
            raise BadLogError(
                f"{self.source}: {self.topic}: message {self.messages} has {axes.size} axes; "
                "expected at least 6 (spacenav x y z rx ry rz)"
            )
        self.frame_id = self.frame_id or msg.header.frame_id
        self.buffer.next_row(_stamp(msg.header), log_ns)[:] = axes[:6] * self._scale

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.times(),)

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.log_times(),)

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 6) twists, timed by the topic's rule."""
        t_ns, rows = _timed(self.source, self.topic, self.buffer, time)
        check_finite(self.source, self.topic, rows, _TWIST_FIELDS)
        return t_ns, rows


_TWIST_DECODERS: Mapping[str, Callable[[TwistSink, Msg, int], None]] = {
    TWIST: TwistSink._twist,
    TWIST_STAMPED: TwistSink._twist_stamped,
    JOY: TwistSink._joy,
}


class JointSink:
    """Joint states of two named groups (arm, wheels), matched by name in any order.

    A message contributes to a group when it names every joint of that group, so that
    arm and wheels may come in one message or in separate ones; other joints are ignored.
    """

    def __init__(
        self,
        source: Path,
        topic: str,
        *,
        arm_names: Sequence[str],
        wheel_names: Sequence[str],
        capacity: int,
        renames: Mapping[str, str] | None = None,
        cdr: bool = True,
        deserialize: Callable[[bytes | memoryview], Msg] | None = None,
    ) -> None:
        self.source, self.topic, self.stamped = source, topic, True
        self.arm_names, self.wheel_names = tuple(arm_names), tuple(wheel_names)
        # Columns: q then qd, so one row write per message; qd is NaN when absent.
        self.arm = RowBuffer(2 * len(arm_names), capacity)
        self.wheels = RowBuffer(2 * len(wheel_names), capacity if wheel_names else 16)
        self.received = RowBuffer(0, capacity)  # stamp and log time of every message
        self.first_names: tuple[str, ...] | None = None
        self.seen_names: dict[str, None] = {}  # every name met, in order (log names)
        self._renames = dict(renames or {})
        self._index: dict[object, tuple[np.ndarray | None, np.ndarray | None]] = {}
        self._cdr = cdr
        self._parse = parse_cdr if cdr else parse_ros1
        self._deserialize = deserialize
        self._last_key = b""
        self.messages = 0

    def __len__(self) -> int:
        return len(self.arm) + len(self.wheels)

    def _lookup(
        self, key: object, names: tuple[str, ...]
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        if self.first_names is None:
            self.first_names = names
        self.seen_names.update(dict.fromkeys(names))
        renames = self._renames
        where = {renames.get(name, name): i for i, name in enumerate(names)}
        groups = []
        for wanted in (self.arm_names, self.wheel_names):
            ok = bool(wanted) and all(n in where for n in wanted)
            groups.append(np.array([where[n] for n in wanted]) if ok else None)
        self._index[key] = (groups[0], groups[1])
        return groups[0], groups[1]

    def push(self, msg: Msg, log_ns: int) -> None:
        key = tuple(msg.name)
        idx = self._index.get(key) or self._lookup(key, key)
        self._take(_stamp(msg.header), log_ns, len(key), msg.position, msg.velocity, idx)

    def push_raw(self, raw: bytes | memoryview, log_ns: int) -> None:
        """Take one raw message; 2-3 times faster than deserialize then push."""
        parsed = self._parse(raw, self._last_key)
        if parsed is None:
            if self._deserialize is None:
                raise BadLogError(f"{self.source}: {self.topic}: big-endian CDR is not supported")
            self.push(self._deserialize(raw), log_ns)
            return
        t, key, n, pos, vel = parsed
        self._last_key = key
        idx = self._index.get(key) or self._lookup(key, decode_names(key, self._cdr))
        self._take(t, log_ns, n, pos, vel, idx)

    def _take(
        self,
        t: int,
        log_ns: int,
        n_names: int,
        pos: np.ndarray,
        vel: np.ndarray,
        idx: tuple[np.ndarray | None, np.ndarray | None],
    ) -> None:
        if len(pos) != n_names or len(vel) not in (0, n_names):
            raise BadLogError(
                f"{self.source}: {self.topic}: message {self.messages} has {n_names} names, "
                f"{len(pos)} positions and {len(vel)} velocities; expected one position "
                "(and none or one velocity) per name"
            )
        self.messages += 1
        self.received.next_row(t, log_ns)
        for group, buf in zip(idx, (self.arm, self.wheels), strict=True):
            if group is None:
                continue
            row = buf.next_row(t, log_ns)
            k = group.size
            row[:k] = pos[group]
            row[k:] = vel[group] if len(vel) else np.nan

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.received.times(),)  # per message: a message feeds arm and wheels

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.received.log_times(),)

    def arrays(
        self, group: str, time: TopicTime
    ) -> tuple[np.ndarray, tuple[str, ...], np.ndarray, np.ndarray] | None:
        """Validated (times [ns], names, (N, n) q, (N, n) qd) of "arm" or "wheels", or None.

        Times follow the topic's rule; samples it drops (zero stamps) are left out.
        """
        buf, names = (
            (self.arm, self.arm_names) if group == "arm" else (self.wheels, self.wheel_names)
        )
        if not len(buf):
            return None
        t_ns, rows = _timed(self.source, self.topic, buf, time)
        if not t_ns.size:
            return None
        n = len(names)
        fields = [f"position of {j}" for j in names] + [f"velocity of {j}" for j in names]
        # A whole-NaN velocity block is a message without velocities; a single NaN is bad data.
        absent = np.zeros(rows.shape, dtype=bool)
        absent[:, n:] = np.isnan(rows[:, n:]).all(axis=1, keepdims=True)
        check_finite(self.source, self.topic, rows, fields, allow_nan=absent)
        return t_ns, names, rows[:, :n], rows[:, n:]


_BASE_FIELDS = (
    "pose.position.x",
    "pose.position.y",
    "orientation (yaw)",
    "twist.linear.x",
    "twist.angular.z",
)


class BaseSink:
    """Planar base pose from nav_msgs/Odometry, or from the base frame's transforms in /tf."""

    def __init__(
        self,
        source: Path,
        topic: str,
        *,
        msgtype: str,
        base_frame: str,
        capacity: int,
    ) -> None:
        self.source, self.topic, self.stamped = source, topic, True
        self.base_frame = base_frame.lstrip("/")
        # Columns: x, y, yaw, v, omega.
        self.buffer = RowBuffer(5, capacity)
        self.frame_id = ""
        self.child_frame_id = ""
        self.child_frames: set[str] = set()
        self._decode = _BASE_DECODERS[msgtype]
        self.messages = 0

    def __len__(self) -> int:
        return len(self.buffer)

    def push(self, msg: Msg, log_ns: int) -> None:
        self._decode(self, msg, log_ns)
        self.messages += 1

    def _odometry(self, msg: Msg, log_ns: int) -> None:
        if not self.frame_id:
            self.frame_id, self.child_frame_id = msg.header.frame_id, msg.child_frame_id
        pose, tw = msg.pose.pose, msg.twist.twist
        self.buffer.next_row(_stamp(msg.header), log_ns)[:] = (
            pose.position.x,
            pose.position.y,
            _yaw(pose.orientation),
            tw.linear.x,
            tw.angular.z,
        )

    def _tf(self, msg: Msg, log_ns: int) -> None:
        for tf in msg.transforms:
            child = tf.child_frame_id.lstrip("/")
            self.child_frames.add(child)
            if child != self.base_frame:
                continue
            parent = tf.header.frame_id.lstrip("/")
            if not self.frame_id:
                self.frame_id, self.child_frame_id = parent, child
            elif parent != self.frame_id:
                continue  # the first parent seen fixes the frame; others would mix frames
            tr = tf.transform
            self.buffer.next_row(_stamp(tf.header), log_ns)[:] = (
                tr.translation.x,
                tr.translation.y,
                _yaw(tr.rotation),
                np.nan,
                np.nan,
            )

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.times(),)

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.log_times(),)

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 5) rows x, y, yaw (unwrapped), v, omega."""
        t_ns, rows = _timed(self.source, self.topic, self.buffer, time)
        rows = rows.copy()
        allow = np.zeros(rows.shape, dtype=bool)
        allow[:, 3:] = self._decode is BaseSink._tf  # /tf carries no velocities
        check_finite(self.source, self.topic, rows, _BASE_FIELDS, allow_nan=allow)
        rows[:, 2] = np.unwrap(rows[:, 2])
        return t_ns, rows


_BASE_DECODERS: Mapping[str, Callable[[BaseSink, Msg, int], None]] = {
    ODOMETRY: BaseSink._odometry,
    TF2: BaseSink._tf,
    TF1: BaseSink._tf,
}


class PoseSink:
    """Measured poses from geometry_msgs/PoseStamped."""

    def __init__(self, source: Path, topic: str, capacity: int) -> None:
        self.source, self.topic, self.stamped = source, topic, True
        self.buffer = RowBuffer(16, capacity)
        self.frame_id = ""
        self.messages = 0

    def __len__(self) -> int:
        return len(self.buffer)

    def push(self, msg: Msg, log_ns: int) -> None:
        self.messages += 1
        self.frame_id = self.frame_id or msg.header.frame_id
        T = pose_matrix(msg.pose.position, msg.pose.orientation)
        self.buffer.next_row(_stamp(msg.header), log_ns)[:] = T.ravel()

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.times(),)

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.log_times(),)

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 4, 4) poses."""
        t_ns, rows = _timed(self.source, self.topic, self.buffer, time)
        fields = [f"pose element T[{i // 4},{i % 4}]" for i in range(16)]
        check_finite(self.source, self.topic, rows, fields)
        return t_ns, rows.reshape(-1, 4, 4)
