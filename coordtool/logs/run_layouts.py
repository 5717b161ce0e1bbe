"""CDR layouts of the messages a run log holds."""

from __future__ import annotations

from collections.abc import Sequence

from coordtool.logs.cdr import CdrLayout, LayoutBuilder

__all__ = [
    "joint_state_layout",
    "odometry_layout",
    "pose_stamped_layout",
    "string_message",
    "tf_layout",
    "twist_layout",
]

_ZERO_COV = [0.0] * 36


def twist_layout() -> CdrLayout:
    """geometry_msgs/Twist; slot v: linear xyz, angular xyz."""
    b = LayoutBuilder()
    b.f64("v", 6)
    return b.build()


def joint_state_layout(names: Sequence[str]) -> CdrLayout:
    """sensor_msgs/JointState with fixed names; slots stamp_*, position, velocity; no effort."""
    b = LayoutBuilder()
    b.header("stamp", "")
    b.u32(len(names))
    for name in names:
        b.string(name)
    b.f64_seq("position", len(names))
    b.f64_seq("velocity", len(names))
    b.u32(0)
    return b.build()


def odometry_layout(frame_id: str, child_frame_id: str) -> CdrLayout:
    """nav_msgs/Odometry; slots stamp_*, pose (xyz, xyzw), twist (6); zero covariances."""
    b = LayoutBuilder()
    b.header("stamp", frame_id)
    b.string(child_frame_id)
    b.f64("pose", 7)
    b.f64_const(_ZERO_COV)
    b.f64("twist", 6)
    b.f64_const(_ZERO_COV)
    return b.build()


def pose_stamped_layout(frame_id: str) -> CdrLayout:
    """geometry_msgs/PoseStamped; slots stamp_*, pose (xyz, quaternion xyzw)."""
    b = LayoutBuilder()
    b.header("stamp", frame_id)
    b.f64("pose", 7)
    return b.build()


def tf_layout(frames: Sequence[tuple[str, str]]) -> CdrLayout:
    """tf2_msgs/TFMessage of fixed (parent, child) frames; slots s{i}_*, T{i} (xyz, xyzw)."""
    b = LayoutBuilder()
    b.u32(len(frames))
    for i, (parent, child) in enumerate(frames):
        b.header(f"s{i}", parent)
        b.string(child)
        b.f64(f"T{i}", 7)
    return b.build()


def string_message(text: str) -> bytes:
    """std_msgs/String, serialized."""
    b = LayoutBuilder()
    b.string(text)
    return bytes(b.buf)
