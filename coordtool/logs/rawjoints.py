"""Parse sensor_msgs/JointState straight from CDR or ROS 1 bytes: the hot path of reading.

Joint names repeat in every message, so they are not decoded: their raw bytes are a key
for the name -> column lookup, decoded only the first time a key is met. Positions and
velocities are numpy views of the message bytes.
"""

from __future__ import annotations

import struct

import numpy as np

__all__ = ["RawJointState", "decode_names", "parse_cdr", "parse_ros1"]

_NS = 1_000_000_000
_U32 = struct.Struct("<I")
_CDR_HEAD = struct.Struct("<iII")  # sec, nanosec, len(frame_id)
_ROS1_HEAD = struct.Struct("<IIII")  # seq, sec, nsec, len(frame_id)
_CDR_LE = 1  # second byte of the CDR encapsulation header; 0 is big-endian

# (stamp [ns], raw bytes of the name sequence, number of names, (n,) position, (m,) velocity)
RawJointState = tuple[int, bytes, int, np.ndarray, np.ndarray]


def _names_end(raw: bytes | memoryview, start: int, known: bytes, cdr: bool) -> int:
    """Offset just after the name sequence that starts at start."""
    # Names rarely change between messages: when the previous sequence is there again,
    # skip the walk over the strings.
    if known and isinstance(raw, bytes) and raw.startswith(known, start):
        return start + len(known)
    (n,) = _U32.unpack_from(raw, start)
    off = start + 4
    for _ in range(n):
        if cdr:
            off += -off % 4
        (size,) = _U32.unpack_from(raw, off)
        off += 4 + size
    return off


def parse_cdr(raw: bytes | memoryview, known: bytes = b"") -> RawJointState | None:
    """Split a little-endian CDR JointState; None for big-endian data (decode it the slow way).

    Args:
        raw: the serialized message, with its 4-byte encapsulation header.
        known: the name sequence of the previous message, if any (a shortcut).

    Raises:
        struct.error, ValueError: the bytes end early.
    """
    if raw[1] != _CDR_LE:
        return None
    # Alignment in CDR counts from the end of the 4-byte encapsulation header.
    sec, nanosec, size = _CDR_HEAD.unpack_from(raw, 4)
    start = 16 + size
    start += -start % 4
    off = _names_end(raw, start, known, cdr=True)
    key = known if off - start == len(known) and known else bytes(raw[start:off])
    (n,) = _U32.unpack_from(key, 0)
    off += -off % 4
    (n_pos,) = _U32.unpack_from(raw, off)
    off += 4
    if n_pos:  # doubles align to 8, but only when there are any
        off += -(off - 4) % 8
    position = np.frombuffer(raw, "<f8", n_pos, off)
    off += 8 * n_pos
    off += -off % 4
    (n_vel,) = _U32.unpack_from(raw, off)
    off += 4
    if n_vel:
        off += -(off - 4) % 8
    velocity = np.frombuffer(raw, "<f8", n_vel, off)
    return sec * _NS + nanosec, key, n, position, velocity


def parse_ros1(raw: bytes | memoryview, known: bytes = b"") -> RawJointState:
    """Split a ROS 1 JointState (little-endian, unaligned).

    Args:
        raw: the serialized message.
        known: the name sequence of the previous message, if any (a shortcut).

    Raises:
        struct.error, ValueError: the bytes end early.
    """
    _, sec, nsec, size = _ROS1_HEAD.unpack_from(raw, 0)
    start = 16 + size
    off = _names_end(raw, start, known, cdr=False)
    key = known if off - start == len(known) and known else bytes(raw[start:off])
    (n,) = _U32.unpack_from(key, 0)
    (n_pos,) = _U32.unpack_from(raw, off)
    position = np.frombuffer(raw, "<f8", n_pos, off + 4)
    off += 4 + 8 * n_pos
    (n_vel,) = _U32.unpack_from(raw, off)
    velocity = np.frombuffer(raw, "<f8", n_vel, off + 4)
    return sec * _NS + nsec, key, n, position, velocity


def decode_names(key: bytes, cdr: bool) -> tuple[str, ...]:
    """The joint names in the raw name sequence of parse_cdr or parse_ros1.

    Args:
        key: the raw bytes, starting at the sequence count (4-aligned in CDR).
        cdr: CDR strings carry a NUL and align to 4; ROS 1 strings do neither.
    """
    (n,) = _U32.unpack_from(key, 0)
    off, names = 4, []
    for _ in range(n):
        if cdr:
            off += -off % 4
        (size,) = _U32.unpack_from(key, off)
        text = key[off + 4 : off + 4 + size]
        names.append((text[:-1] if cdr and text.endswith(b"\0") else text).decode())
        off += 4 + size
    return tuple(names)
