"""Fixed-layout ROS 2 CDR messages packed in blocks: a template plus numpy columns at offsets."""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np

__all__ = ["CdrLayout", "LayoutBuilder"]

_HEADER = b"\x00\x01\x00\x00"  # CDR little endian, no options


@dataclass(frozen=True, slots=True)
class CdrLayout:
    """A message whose strings and sequence lengths are fixed: only numbers change.

    Attributes:
        template: (size,) uint8 serialized message with zeros in the slots.
        slots: name -> (byte offset, numpy dtype, count) of each changing field run.
    """

    template: np.ndarray
    slots: dict[str, tuple[int, str, int]]

    @property
    def size(self) -> int:
        """Bytes per message."""
        return int(self.template.size)

    def pack(self, columns: dict[str, np.ndarray]) -> np.ndarray:
        """(K, size) uint8 messages from (K, count) columns, one per slot.

        Args:
            columns: slot name -> (K,) or (K, count) values (cast to the slot's dtype).
        """
        k = next(iter(columns.values())).shape[0]
        out = np.empty((k, self.size), dtype=np.uint8)
        out[:] = self.template
        for name, (offset, dtype, count) in self.slots.items():
            values = np.ascontiguousarray(columns[name], dtype=dtype).reshape(k, count)
            width = values.itemsize * count
            out[:, offset : offset + width] = values.view(np.uint8).reshape(k, width)
        return out


@dataclass(slots=True)
class LayoutBuilder:
    """Writes a CDR template field by field, noting where the changing numbers go.

    Alignment is relative to the end of the 4-byte encapsulation header, as in ROS 2.
    """

    buf: bytearray = field(default_factory=lambda: bytearray(_HEADER))
    slots: dict[str, tuple[int, str, int]] = field(default_factory=dict)

    def _align(self, n: int) -> None:
        self.buf += b"\x00" * ((-(len(self.buf) - 4)) % n)

    def u32(self, value: int) -> None:
        """A constant uint32."""
        self._align(4)
        self.buf += struct.pack("<I", value)

    def string(self, text: str) -> None:
        """A constant string."""
        data = text.encode()
        self.u32(len(data) + 1)
        self.buf += data + b"\x00"

    def stamp(self, name: str) -> None:
        """builtin_interfaces/Time: int32 sec, uint32 nanosec, as slots name_sec, name_nsec."""
        self._slot(f"{name}_sec", "<i4", 1)
        self._slot(f"{name}_nsec", "<u4", 1)

    def header(self, name: str, frame_id: str) -> None:
        """std_msgs/Header with a changing stamp."""
        self.stamp(name)
        self.string(frame_id)

    def f64(self, name: str, count: int) -> None:
        """count consecutive float64 values as one slot."""
        self._slot(name, "<f8", count)

    def f64_const(self, values: list[float]) -> None:
        """Constant float64 values."""
        self._align(8)
        self.buf += struct.pack(f"<{len(values)}d", *values)

    def f64_seq(self, name: str, count: int) -> None:
        """sequence<float64> of a fixed length."""
        self.seq(name, "<f8", count)

    def seq(self, name: str, dtype: str, count: int) -> None:
        """sequence<dtype> of a fixed length (e.g. "<f4" float32, "<i4" int32)."""
        self.u32(count)
        if count:
            self._slot(name, dtype, count)

    def _slot(self, name: str, dtype: str, count: int) -> None:
        size = np.dtype(dtype).itemsize
        self._align(size)
        self.slots[name] = (len(self.buf), dtype, count)
        self.buf += b"\x00" * (size * count)

    def build(self) -> CdrLayout:
        """The finished layout."""
        return CdrLayout(np.frombuffer(bytes(self.buf), dtype=np.uint8).copy(), dict(self.slots))
