"""ROS 2 message definitions and builders of the messages coordtool writes."""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np
from rosbags.typesys import Stores, get_typestore

from coordtool.logs.msgdefs import MESSAGE_DEFINITIONS

# Bags that embed no message definitions (rosbag2 before Iron) are decoded with these, and
# the messages coordtool writes are defined by them (logs.msgdefs holds those as text).
DEFAULT_TYPESTORE = Stores.ROS2_HUMBLE

__all__ = [
    "DEFAULT_TYPESTORE",
    "WRITTEN_TYPES",
    "header",
    "message_definition",
    "pose",
    "quaternion_from_rpy",
]

# Every type coordtool writes; their definitions are embedded so any viewer decodes them
# (logs.msgdefs holds their text, so that writing needs no type store).
WRITTEN_TYPES = tuple(MESSAGE_DEFINITIONS)

_NS = 1_000_000_000

# Plain dicts are what mcap_ros2's encoder reads fastest; they never leave this package.
Message = dict[str, object]


@cache
def message_definition(msgtype: str) -> str:
    """The ros2msg text of a type with its dependencies, from rosbags' ROS 2 type store."""
    return get_typestore(DEFAULT_TYPESTORE).generate_msgdef(msgtype, ros_version=2)[0]


def header(t_ns: int, frame_id: str) -> Message:
    """std_msgs/Header at t_ns [ns] in frame_id."""
    return {"stamp": {"sec": t_ns // _NS, "nanosec": t_ns % _NS}, "frame_id": frame_id}


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """(x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return (
        float(sr * cp * cy - cr * sp * sy),
        float(cr * sp * cy + sr * cp * sy),
        float(cr * cp * sy - sr * sp * cy),
        float(cr * cp * cy + sr * sp * sy),
    )


def _xyz(v: Sequence[float] | np.ndarray) -> Message:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _xyzw(q: Sequence[float]) -> Message:
    return {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}


def pose(position: Sequence[float], rpy: Sequence[float]) -> Message:
    """geometry_msgs/Pose from a position [m] and roll, pitch, yaw [rad]."""
    return {"position": _xyz(position), "orientation": _xyzw(quaternion_from_rpy(*rpy))}
