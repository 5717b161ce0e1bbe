"""CDR layouts of the messages a run log holds, and vectorized pose and quaternion helpers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from coordtool.logs.cdr import CdrLayout, LayoutBuilder

__all__ = [
    "joint_state_layout",
    "odometry_layout",
    "pose_stamped_layout",
    "quaternions_from_matrices",
    "quaternions_from_rpy",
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


def quaternions_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(K, 4) x, y, z, w of R = Rz(yaw) Ry(pitch) Rx(roll), from (K, 3) roll, pitch, yaw [rad]."""
    half = rpy / 2
    cr, cp, cy = np.cos(half).T
    sr, sp, sy = np.sin(half).T
    return np.column_stack([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])  # fmt: skip


def quaternions_from_matrices(R: np.ndarray) -> np.ndarray:
    """(K, 4) x, y, z, w of (K, 3, 3) rotations (Shepperd's method, as rosmsg's one-at-a-time)."""
    out = np.empty((R.shape[0], 4))
    tr = np.trace(R, axis1=1, axis2=2)
    pos = tr > 0
    if pos.any():
        Rp = R[pos]
        s = 2.0 * np.sqrt(tr[pos] + 1.0)
        out[pos] = np.column_stack(
            [
                (Rp[:, 2, 1] - Rp[:, 1, 2]) / s,
                (Rp[:, 0, 2] - Rp[:, 2, 0]) / s,
                (Rp[:, 1, 0] - Rp[:, 0, 1]) / s,
                s / 4,
            ]
        )
    diag = np.argmax(np.diagonal(R, axis1=1, axis2=2), axis=1)
    for i in range(3):
        sel = ~pos & (diag == i)
        if not sel.any():
            continue
        j, k = (i + 1) % 3, (i + 2) % 3
        Rs = R[sel]
        s = 2.0 * np.sqrt(1.0 + Rs[:, i, i] - Rs[:, j, j] - Rs[:, k, k])
        v = np.empty((Rs.shape[0], 4))
        v[:, i] = s / 4
        v[:, j] = (Rs[:, j, i] + Rs[:, i, j]) / s
        v[:, k] = (Rs[:, k, i] + Rs[:, i, k]) / s
        v[:, 3] = (Rs[:, k, j] - Rs[:, j, k]) / s
        out[sel] = v
    return out
