"""The device's sensor_msgs/Joy states of a live recording, packed as MCAP records in bulk."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from coordtool.logs.cdr import CdrLayout, LayoutBuilder
from coordtool.logs.mcap_records import message_records
from coordtool.logs.run_packer import NS
from coordtool.logs.step_records import StepRecords

__all__ = ["JoyMessage", "JoyPacker"]


@dataclass(frozen=True, slots=True)
class JoyMessage:
    """One sensor_msgs/Joy of the device.

    Attributes:
        t_ns: log time and stamp [ns].
        axes: normalised axes (spacenav_node's order: lin x y z, ang x y z).
        buttons: pressed state (0/1) of each button.
    """

    t_ns: int
    axes: Sequence[float]
    buttons: Sequence[int]


def _joy_layout(axes: int, buttons: int) -> CdrLayout:
    """sensor_msgs/Joy with an empty frame id; slots stamp_*, axes (float32), buttons (int32)."""
    b = LayoutBuilder()
    b.header("stamp", "")
    b.seq("axes", "<f4", axes)
    b.seq("buttons", "<i4", buttons)
    return b.build()


class JoyPacker:
    """The Joy messages of one channel, window by window (a source of write_trace_log).

    Messages of a window are packed together per shape (number of axes and buttons): the
    buttons seen grow during a session, so the records differ in length.
    """

    def __init__(self, joy: Sequence[JoyMessage], channel: int) -> None:
        self.joy, self.channel = joy, channel
        self.steps = len(joy)
        self._t = np.array([j.t_ns for j in joy], dtype=np.int64)
        self._layouts: dict[tuple[int, int], CdrLayout] = {}

    def t_ns(self, a: int, b: int) -> np.ndarray:
        """(b - a,) log times of messages a..b [ns]."""
        return self._t[a:b]

    def pack(self, a: int, b: int) -> StepRecords:
        """The records of messages a..b, one message a step."""
        t = self._t[a:b]
        window = self.joy[a:b]
        shapes = [(len(j.axes), len(j.buttons)) for j in window]
        records: list[np.ndarray] = [np.empty(0, np.uint8)] * len(window)
        for shape in dict.fromkeys(shapes):
            at = [i for i, s in enumerate(shapes) if s == shape]
            layout = self._layouts.get(shape) or self._layouts.setdefault(
                shape, _joy_layout(*shape)
            )
            ts = t[at]
            columns = {"stamp_sec": ts // NS, "stamp_nsec": ts % NS}
            if shape[0]:
                columns["axes"] = np.array([window[i].axes for i in at], dtype=np.float32)
            if shape[1]:
                columns["buttons"] = np.array([window[i].buttons for i in at], dtype=np.int32)
            for i, record in zip(
                at, message_records(self.channel, ts, layout.pack(columns)), strict=True
            ):
                records[i] = record
        sizes = np.array([r.size for r in records], dtype=np.int64)
        k = len(window)
        return StepRecords(
            blob=np.concatenate(records) if records else np.empty(0, np.uint8),
            step_bytes=sizes,
            t_ns=t,
            channel_ids=np.array([self.channel]),
            present=np.ones((k, 1), dtype=bool),
            offsets=np.zeros((k, 1), dtype=np.int64),
        )
