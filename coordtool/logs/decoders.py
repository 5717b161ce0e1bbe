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
from coordtool.logs.timing import TimeRule, TopicTime, sample_times
from coordtool.logs.topics import (
    JOY,
    ODOMETRY,
    TF1,
    TF2,
    TWIST,
    TWIST_STAMPED,
)
from coordtool.logs.validate import (
    check_finite,
    check_quaternions,
    check_stamps,
    check_times,
    unit_quaternion,
)

__all__ = [
    "MAX_POSITION",
    "MAX_SPEED",
    "BaseSink",
    "JointSink",
    "JoyScale",
    "PoseSink",
    "Sink",
    "TwistSink",
    "pose_matrix",
    "skipped_note",
]

# rosbags builds message classes at run time, so messages are typed Any here and nowhere
# else: every sink turns them into numpy rows at once.
Msg = Any
_NS = 1_000_000_000

# Magnitudes beyond these are absurd, not data (SI units): a robot log never holds them.
MAX_SPEED = 1e3  # twists [m/s, rad/s], joint and wheel velocities [rad/s or m/s]
MAX_POSITION = 1e8  # positions [m] (UTM coordinates are ~1e7), joint angles [rad]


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
    if time.rule is TimeRule.HEADER:
        check_stamps(source, topic, buf.times(), time.log_choice)
    keep, t_ns = sample_times(buf.times(), buf.log_times(), time)
    rows = buf.values()[keep] if not keep.all() else buf.values()
    check_times(source, topic, t_ns, time.log_choice)
    return t_ns, rows


def _yaw_norm(q: Msg) -> tuple[float, float]:
    """(yaw [rad] of the normalised quaternion (z-y-x Euler convention), its norm)."""
    x, y, z, w, norm = unit_quaternion(q.x, q.y, q.z, q.w)
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))), norm


def pose_matrix(position: Msg, q: tuple[float, float, float, float]) -> np.ndarray:
    """(4, 4) homogeneous matrix of a geometry_msgs position and a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = position.x, position.y, position.z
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
        check_finite(self.source, self.topic, rows, _TWIST_FIELDS, bound=MAX_SPEED)
        return t_ns, rows


_TWIST_DECODERS: Mapping[str, Callable[[TwistSink, Msg, int], None]] = {
    TWIST: TwistSink._twist,
    TWIST_STAMPED: TwistSink._twist_stamped,
    JOY: TwistSink._joy,
}


# (arm columns, wheel columns, arm joints lacking, wheel joints lacking) of a name list
_Layout = tuple[np.ndarray | None, np.ndarray | None, tuple[str, ...], tuple[str, ...]]


def skipped_note(sink: JointSink, group: int) -> str | None:
    """One line on the messages of a JointSink that named a group only in part, or None."""
    skipped = sink.skipped[group]
    if not skipped:
        return None
    what = ("arm", "wheel")[group]
    total = sum(skipped.values())
    lacking, count = max(skipped.items(), key=lambda kv: kv[1])
    return (
        f"{sink.topic}: {total} of {sink.messages} messages name only some {what} joints "
        f"and give no {what} sample (most often lacking {', '.join(lacking)}: {count})"
    )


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
        self._index: dict[object, _Layout] = {}
        # per group, {joints lacking: messages}: messages naming some of the group's
        # joints but not all, which give no sample of it (reported, not silently dropped)
        self.skipped: tuple[dict[tuple[str, ...], int], dict[tuple[str, ...], int]] = ({}, {})
        self._cdr = cdr
        self._parse = parse_cdr if cdr else parse_ros1
        self._deserialize = deserialize
        self._last_key = b""
        self.messages = 0

    def __len__(self) -> int:
        return len(self.arm) + len(self.wheels)

    def _lookup(self, key: object, names: tuple[str, ...]) -> _Layout:
        if self.first_names is None:
            self.first_names = names
        self.seen_names.update(dict.fromkeys(names))
        renames = self._renames
        where: dict[str, int] = {}
        for i, name in enumerate(names):
            mapped = renames.get(name, name)
            if mapped in where:
                twice = name if mapped == name else f"{name} (mapped to {mapped})"
                raise BadLogError(
                    f"{self.source}: {self.topic}: message {self.messages} names joint "
                    f"{twice} twice; expected each joint once"
                )
            where[mapped] = i
        groups = []
        partial: list[tuple[str, ...]] = []
        for wanted in (self.arm_names, self.wheel_names):
            lacking = tuple(n for n in wanted if n not in where)
            ok = bool(wanted) and not lacking
            groups.append(np.array([where[n] for n in wanted]) if ok else None)
            # some of the group's joints but not all: the message gives no sample of it
            partial.append(lacking if lacking and len(lacking) < len(wanted) else ())
        layout = (groups[0], groups[1], partial[0], partial[1])
        self._index[key] = layout
        return layout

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
        idx: _Layout,
    ) -> None:
        if len(pos) != n_names or len(vel) not in (0, n_names):
            raise BadLogError(
                f"{self.source}: {self.topic}: message {self.messages} has {n_names} names, "
                f"{len(pos)} positions and {len(vel)} velocities; expected one position "
                "(and none or one velocity) per name"
            )
        self.messages += 1
        self.received.next_row(t, log_ns)
        arm, wheels, arm_lacking, wheels_lacking = idx
        for group, buf, lacking, skipped in (
            (arm, self.arm, arm_lacking, self.skipped[0]),
            (wheels, self.wheels, wheels_lacking, self.skipped[1]),
        ):
            if group is None:
                if lacking:
                    skipped[lacking] = skipped.get(lacking, 0) + 1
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
        bound = [MAX_POSITION] * n + [MAX_SPEED] * n
        check_finite(self.source, self.topic, rows, fields, allow_nan=absent, bound=bound)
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
        # Columns: x, y, yaw, v, omega, and the norm the quaternion had (checked in arrays).
        self.buffer = RowBuffer(6, capacity)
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
        yaw, norm = _yaw_norm(pose.orientation)
        self.buffer.next_row(_stamp(msg.header), log_ns)[:] = (
            pose.position.x,
            pose.position.y,
            yaw,
            tw.linear.x,
            tw.angular.z,
            norm,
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
            yaw, norm = _yaw_norm(tr.rotation)
            self.buffer.next_row(_stamp(tf.header), log_ns)[:] = (
                tr.translation.x,
                tr.translation.y,
                yaw,
                np.nan,
                np.nan,
                norm,
            )

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.times(),)

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.log_times(),)

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 5) rows x, y, yaw (unwrapped), v, omega."""
        t_ns, rows = _timed(self.source, self.topic, self.buffer, time)
        check_quaternions(self.source, self.topic, rows[:, 5])
        rows = rows[:, :5].copy()
        allow = np.zeros(rows.shape, dtype=bool)
        allow[:, 3:] = self._decode is BaseSink._tf  # /tf carries no velocities
        bound = (MAX_POSITION, MAX_POSITION, np.inf, MAX_SPEED, MAX_SPEED)
        check_finite(self.source, self.topic, rows, _BASE_FIELDS, allow_nan=allow, bound=bound)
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
        self.buffer = RowBuffer(17, capacity)  # T row by row, the quaternion's norm
        self.frame_id = ""
        self.messages = 0

    def __len__(self) -> int:
        return len(self.buffer)

    def push(self, msg: Msg, log_ns: int) -> None:
        self.messages += 1
        self.frame_id = self.frame_id or msg.header.frame_id
        q = msg.pose.orientation
        x, y, z, w, norm = unit_quaternion(q.x, q.y, q.z, q.w)
        row = self.buffer.next_row(_stamp(msg.header), log_ns)
        row[:16] = pose_matrix(msg.pose.position, (x, y, z, w)).ravel()
        row[16] = norm

    def stamps(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.times(),)

    def log_times(self) -> tuple[np.ndarray, ...]:
        return (self.buffer.log_times(),)

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 4, 4) poses."""
        t_ns, rows = _timed(self.source, self.topic, self.buffer, time)
        check_quaternions(self.source, self.topic, rows[:, 16])
        rows = rows[:, :16]
        fields = [f"pose element T[{i // 4},{i % 4}]" for i in range(16)]
        check_finite(self.source, self.topic, rows, fields, bound=MAX_POSITION)
        return t_ns, rows.reshape(-1, 4, 4)
