"""Per-role sinks that turn decoded ROS messages into rows of numpy buffers.

The operator's twists, the base pose and the end-effector pose here; the joint states in
coordtool.logs.joint_sink; what every sink shares in coordtool.logs.sink_base.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordtool.errors import BadLogError
from coordtool.logs.joint_sink import JointSink, skipped_note
from coordtool.logs.row_files import rows_buffer
from coordtool.logs.run_topics import TF_STATIC_TOPIC
from coordtool.logs.sink_base import (
    MAX_POSITION,
    MAX_SPEED,
    Msg,
    OneBuffer,
    Sink,
    header_stamp,
    timed_rows,
)
from coordtool.logs.timing import TopicTime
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
    first_bad_quaternion,
    quaternion_error,
    unit_quaternion,
)

__all__ = [
    "BASE_BOUNDS",
    "BASE_FIELDS",
    "MAX_POSITION",
    "MAX_SPEED",
    "POSE_FIELDS",
    "TWIST_FIELDS",
    "BaseSink",
    "JointSink",
    "JoyScale",
    "PoseSink",
    "Sink",
    "TwistSink",
    "pose_matrix",
    "skipped_note",
]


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


TWIST_FIELDS = ("linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z")


def _twist_row(tw: Msg, row: np.ndarray) -> None:
    row[:] = tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z


class TwistSink(OneBuffer):
    """Operator twists from Twist, TwistStamped or spacenav Joy messages."""

    def __init__(
        self,
        source: Path,
        topic: str,
        *,
        msgtype: str,
        joy_scale: JoyScale,
        capacity: int,
        expect: int = 0,
        spill: Path | None = None,
    ) -> None:
        self.source, self.topic = source, topic
        self.stamped = msgtype != TWIST
        self.buffer = rows_buffer(spill, "commands", 6, capacity, expect)
        self.frame_id = ""
        self._scale = np.repeat([joy_scale.linear_mps, joy_scale.angular_rad_s], 3)
        self._decode = _TWIST_DECODERS[msgtype]
        self.messages = 0

    def push(self, msg: Msg, log_ns: int) -> None:
        self._decode(self, msg, log_ns)
        self.messages += 1

    def _twist(self, msg: Msg, log_ns: int) -> None:
        _twist_row(msg, self.buffer.next_row(0, log_ns))

    def _twist_stamped(self, msg: Msg, log_ns: int) -> None:
        self.frame_id = self.frame_id or msg.header.frame_id
        _twist_row(msg.twist, self.buffer.next_row(header_stamp(msg.header), log_ns))

    def _joy(self, msg: Msg, log_ns: int) -> None:
        axes = np.asarray(msg.axes, dtype=float)
        if axes.size < 6:
            raise BadLogError(
                f"{self.source}: {self.topic}: message {self.messages} has {axes.size} axes; "
                "expected at least 6 (spacenav x y z rx ry rz)"
            )
        self.frame_id = self.frame_id or msg.header.frame_id
        self.buffer.next_row(header_stamp(msg.header), log_ns)[:] = axes[:6] * self._scale

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 6) twists, timed by the topic's rule."""
        t_ns, rows = timed_rows(self.source, self.topic, self.buffer, time)
        check_finite(self.source, self.topic, rows, TWIST_FIELDS, bound=MAX_SPEED)
        return t_ns, rows


_TWIST_DECODERS: Mapping[str, Callable[[TwistSink, Msg, int], None]] = {
    TWIST: TwistSink._twist,
    TWIST_STAMPED: TwistSink._twist_stamped,
    JOY: TwistSink._joy,
}


BASE_FIELDS = (
    "pose.position.x",
    "pose.position.y",
    "orientation (yaw)",
    "twist.linear.x",
    "twist.angular.z",
)
"""The fields of a base sample's columns (x, y, yaw, v, omega), as errors name them."""
BASE_BOUNDS = (MAX_POSITION, MAX_POSITION, np.inf, MAX_SPEED, MAX_SPEED)
"""The largest magnitude of each base column (the yaw, unwrapped, has none) [m, rad, m/s, rad/s]."""

POSE_FIELDS = tuple(f"pose element T[{i // 4},{i % 4}]" for i in range(16))
"""The fields of an end-effector pose's columns (T row by row), as errors name them."""


class BaseSink(OneBuffer):
    """Planar base pose from nav_msgs/Odometry, or from the base frame's transforms in /tf.

    From /tf: the transforms to the base frame, or, where the base frame hangs below a
    frame of /tf by fixed transforms (``/tf_static``, push_static, e.g. odom -> base_footprint
    on /tf and base_footprint -> base_link on /tf_static), those to that frame composed
    with them. The first frame and parent seen fix the chain; /tf before the /tf_static
    that completes it gives no sample.
    """

    def __init__(
        self,
        source: Path,
        topic: str,
        *,
        msgtype: str,
        base_frame: str,
        capacity: int,
        spill: Path | None = None,
        expect: int = 0,
    ) -> None:
        self.source, self.topic, self.stamped = source, topic, True
        self.base_frame = base_frame.lstrip("/")
        # Columns: x, y, yaw, v, omega, and the norm the quaternion had (checked in arrays).
        self.buffer = rows_buffer(spill, "base", 6, capacity, expect)
        self.frame_id = ""
        self.child_frame_id = ""
        self.child_frames: set[str] = set()
        self._decode = _BASE_DECODERS[msgtype]
        self.messages = 0
        # child -> (parent, T_parent_child, its quaternion's norm)
        self._static: dict[str, tuple[str, np.ndarray, float]] = {}
        # T_frame_base of the base frame and each frame above it through _static
        self._above: dict[str, np.ndarray | None] = {self.base_frame: None}  # None: identity
        self._via = ""  # the /tf child the samples come from, once fixed

    def push(self, msg: Msg, log_ns: int) -> None:
        self._decode(self, msg, log_ns)
        self.messages += 1

    def push_static(self, msg: Msg, log_ns: int) -> None:
        """Note /tf_static's transforms (a TFMessage), for a base frame below a /tf frame."""
        for tf in msg.transforms:
            r = tf.transform.rotation
            x, y, z, w, norm = unit_quaternion(r.x, r.y, r.z, r.w)
            T = pose_matrix(tf.transform.translation, (x, y, z, w))
            self._static[tf.child_frame_id.lstrip("/")] = (tf.header.frame_id.lstrip("/"), T, norm)
        frame, T_frame_base = self.base_frame, np.eye(4)
        walked = {frame}
        while frame in self._static:
            parent, T_parent, norm = self._static[frame]
            if first_bad_quaternion(np.array([norm])) is not None:  # as a /tf sample's would be
                where = f"the transform {parent} -> {frame} (on {self.base_frame}'s chain)"
                raise quaternion_error(self.source, TF_STATIC_TOPIC, where, norm)
            if parent in walked:  # a chain that comes back on itself would never end
                raise BadLogError(
                    f"{self.source}: {TF_STATIC_TOPIC}: the transform {parent} -> {frame} closes "
                    f"a cycle at frame {parent!r} on {self.base_frame}'s chain; expected the "
                    "fixed transforms above the base frame to form a chain without cycles"
                )
            walked.add(parent)
            frame, T_frame_base = parent, T_parent @ T_frame_base
            self._above.setdefault(frame, T_frame_base)

    @property
    def from_tf(self) -> bool:
        """Whether the poses come from /tf, which carries no velocities (NaN columns)."""
        return self._decode is BaseSink._tf

    def _odometry(self, msg: Msg, log_ns: int) -> None:
        if not self.frame_id:
            self.frame_id, self.child_frame_id = msg.header.frame_id, msg.child_frame_id
        pose, tw = msg.pose.pose, msg.twist.twist
        yaw, norm = _yaw_norm(pose.orientation)
        self.buffer.next_row(header_stamp(msg.header), log_ns)[:] = (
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
            if child not in self._above or (self._via and child != self._via):
                continue
            parent = tf.header.frame_id.lstrip("/")
            if not self.frame_id:
                self.frame_id, self.child_frame_id, self._via = parent, self.base_frame, child
            elif parent != self.frame_id:
                continue  # the first parent seen fixes the frame; others would mix frames
            tr, T_child_base = tf.transform, self._above[child]
            if T_child_base is None:  # the base frame itself
                yaw, norm = _yaw_norm(tr.rotation)
                x, y = tr.translation.x, tr.translation.y
            else:
                r = tr.rotation
                qx, qy, qz, qw, norm = unit_quaternion(r.x, r.y, r.z, r.w)
                T = pose_matrix(tr.translation, (qx, qy, qz, qw)) @ T_child_base
                x, y, yaw = T[0, 3], T[1, 3], float(np.arctan2(T[1, 0], T[0, 0]))
            self.buffer.next_row(header_stamp(tf.header), log_ns)[:] = (
                x, y, yaw, np.nan, np.nan, norm,
            )  # fmt: skip

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 5) rows x, y, yaw (unwrapped), v, omega."""
        t_ns, rows = timed_rows(self.source, self.topic, self.buffer, time)
        check_quaternions(self.source, self.topic, rows[:, 5])
        rows = rows[:, :5].copy()
        allow = self.allow_nan(rows)
        check_finite(self.source, self.topic, rows, BASE_FIELDS, allow_nan=allow, bound=BASE_BOUNDS)
        rows[:, 2] = np.unwrap(rows[:, 2])
        return t_ns, rows

    def allow_nan(self, rows: np.ndarray) -> np.ndarray:
        """(K, 5) bool, True where NaN is allowed in rows x, y, yaw, v, omega (K, 5)."""
        allow = np.zeros(rows.shape, dtype=bool)
        allow[:, 3:] = self.from_tf  # /tf carries no velocities
        return allow


_BASE_DECODERS: Mapping[str, Callable[[BaseSink, Msg, int], None]] = {
    ODOMETRY: BaseSink._odometry,
    TF2: BaseSink._tf,
    TF1: BaseSink._tf,
}


class PoseSink(OneBuffer):
    """Measured poses from geometry_msgs/PoseStamped."""

    def __init__(
        self, source: Path, topic: str, capacity: int, spill: Path | None = None, expect: int = 0
    ) -> None:
        self.source, self.topic, self.stamped = source, topic, True
        # T row by row, the quaternion's norm
        self.buffer = rows_buffer(spill, "pose", 17, capacity, expect)
        self.frame_id = ""
        self.messages = 0

    def push(self, msg: Msg, log_ns: int) -> None:
        self.messages += 1
        self.frame_id = self.frame_id or msg.header.frame_id
        q = msg.pose.orientation
        x, y, z, w, norm = unit_quaternion(q.x, q.y, q.z, q.w)
        row = self.buffer.next_row(header_stamp(msg.header), log_ns)
        row[:16] = pose_matrix(msg.pose.position, (x, y, z, w)).ravel()
        row[16] = norm

    def arrays(self, time: TopicTime) -> tuple[np.ndarray, np.ndarray]:
        """Validated (N,) times [ns] and (N, 4, 4) poses."""
        t_ns, rows = timed_rows(self.source, self.topic, self.buffer, time)
        check_quaternions(self.source, self.topic, rows[:, 16])
        rows = rows[:, :16]
        check_finite(self.source, self.topic, rows, POSE_FIELDS, bound=MAX_POSITION)
        return t_ns, rows.reshape(-1, 4, 4)
