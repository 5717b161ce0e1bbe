"""The MCAP message records of a source's steps: laid out in bulk, as one structured type.

A step of a controller is four messages of fixed size (joint states, odometry, two poses;
a published step of its /tf source is one): their records (MCAP Message header and CDR
payload) back to back are one struct (StepLayout), so K steps are packed as one (K,)
array: the template copied in, then each changing field written for all K at once, and
the array's bytes are the records.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from mcap.opcode import Opcode

from coordtool.logs.cdr import CdrLayout
from coordtool.logs.mcap_records import MESSAGE_HEADER, MESSAGE_HEADER_BYTES

__all__ = ["StepLayout", "StepRecords", "step_layout", "step_records", "steps_records"]

_HEADER_FIELDS = dict(MESSAGE_HEADER.fields or {})


@dataclass(frozen=True, slots=True)
class StepLayout:
    """The records of one step's messages, each of fixed size, back to back.

    Fields of dtype: ``"{i}.{slot}"`` for each slot of message i's CdrLayout, and
    ``"{i}.log"``, ``"{i}.publish"`` its record's times [ns].

    Attributes:
        dtype: the step (itemsize: bytes of its records).
        template: (itemsize,) uint8 the records with zeros in the fields.
        channel_ids: (C,) each message's channel.
        sizes: (C,) bytes of each message's record.
    """

    dtype: np.dtype
    template: np.ndarray
    channel_ids: np.ndarray
    sizes: np.ndarray

    def offsets(self, names: Sequence[str]) -> np.ndarray:
        """(N,) int64 the byte offsets in a step of the fields names (N)."""
        fields = dict(self.dtype.fields or {})
        return np.array([fields[name][1] for name in names], dtype=np.int64)

    def bytes_of(self, steps: np.ndarray) -> np.ndarray:
        """(k, itemsize) uint8 view of steps (k,)."""
        return steps.view(np.uint8).reshape(steps.size, self.dtype.itemsize)


@dataclass(frozen=True, slots=True)
class StepRecords:
    """The message records of K consecutive steps of one source, step after step.

    Attributes:
        blob: (B,) uint8 every written record, steps in order, each step's in channel order.
        step_bytes: (K,) bytes of each step's records in blob.
        t_ns: (K,) log time of each step [ns].
        channel_ids: (C,) channel of each of a step's C messages.
        present: (K, C) whether each message is written.
        offsets: (K, C) offset of each message from the start of its step's records.
    """

    blob: np.ndarray
    step_bytes: np.ndarray
    t_ns: np.ndarray
    channel_ids: np.ndarray
    present: np.ndarray
    offsets: np.ndarray


def step_records(
    t_ns: np.ndarray,
    channel_ids: list[int],
    records: list[np.ndarray],
    present: list[np.ndarray | None],
) -> StepRecords:
    """Lay out K steps of C messages each (dropping the absent ones) as StepRecords.

    Args:
        t_ns: (K,) log times [ns].
        channel_ids: the C channels.
        records: C arrays (K, R_c) uint8 of Message records.
        present: C masks (K,), None for all present.
    """
    widths = np.array([r.shape[1] for r in records])
    full = np.concatenate(records, axis=1) if len(records) > 1 else records[0]
    return steps_records(t_ns, np.array(channel_ids), full, widths, present)


def steps_records(
    t_ns: np.ndarray,
    channel_ids: np.ndarray,
    full: np.ndarray,
    widths: np.ndarray,
    present: Sequence[np.ndarray | None],
) -> StepRecords:
    """StepRecords of K steps of C messages from their (K, sum(widths)) uint8 records.

    Args:
        t_ns: (K,) log times [ns].
        channel_ids: (C,) the channels.
        full: (K, W) uint8 each step's C records back to back, all present.
        widths: (C,) bytes of each message's record.
        present: C masks (K,), None for all present: the absent records are dropped.
    """
    k, c = t_ns.size, widths.size
    # the usual window has no mask: none is built or applied
    mask = None
    if any(p is not None for p in present):
        mask = np.column_stack([np.ones(k, bool) if p is None else p for p in present])
    if mask is None or mask.all():
        offsets = np.empty((k, c), dtype=np.int64)
        offsets[:] = np.cumsum(widths) - widths
        step_bytes = np.full(k, full.shape[1])
        return StepRecords(
            full.reshape(-1), step_bytes, t_ns, channel_ids, np.ones((k, c), bool), offsets
        )
    sizes = mask * widths
    offsets = np.cumsum(sizes, axis=1) - sizes
    blob = full[np.repeat(mask, widths, axis=1)]
    return StepRecords(blob, mask @ widths, t_ns, channel_ids, mask, offsets)


def step_layout(messages: Sequence[tuple[int, CdrLayout]]) -> StepLayout:
    """The step of messages (channel id, layout), in this order."""
    names: list[str] = []
    formats: list[np.dtype] = []
    offsets: list[int] = []
    template = bytearray()
    sizes = []
    for i, (channel, layout) in enumerate(messages):
        start = len(template)
        header = np.zeros(1, dtype=MESSAGE_HEADER)
        header["op"], header["channel"] = Opcode.MESSAGE, channel
        header["length"] = MESSAGE_HEADER_BYTES - 9 + layout.size
        template += header.tobytes() + layout.template.tobytes()
        sizes.append(MESSAGE_HEADER_BYTES + layout.size)
        for name in ("log", "publish"):
            time_type, time_at = _HEADER_FIELDS[name][:2]
            names.append(f"{i}.{name}")
            formats.append(time_type)
            offsets.append(start + time_at)
        for name, (at, kind, count) in layout.slots.items():
            names.append(f"{i}.{name}")
            formats.append(np.dtype((kind, (count,))) if count > 1 else np.dtype(kind))
            offsets.append(start + MESSAGE_HEADER_BYTES + at)
    dtype = np.dtype(
        {"names": names, "formats": formats, "offsets": offsets, "itemsize": len(template)}
    )
    return StepLayout(
        dtype,
        np.frombuffer(bytes(template), dtype=np.uint8).copy(),
        np.array([c for c, _ in messages]),
        np.array(sizes),
    )
