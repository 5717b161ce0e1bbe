"""An MCAP file written chunk by chunk from message records laid out in bulk (numpy)."""

from __future__ import annotations

import struct
from typing import IO

import numpy as np
import zstandard
from isal.isal_zlib import crc32
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from coordtool.kernels.chunk import message_indexes

__all__ = ["MESSAGE_HEADER", "MESSAGE_HEADER_BYTES", "BulkMcapWriter", "message_records"]

MAGIC = b"\x89MCAP0\r\n"
MESSAGE_HEADER = np.dtype(
    [
        ("op", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log", "<u8"),
        ("publish", "<u8"),
    ]
)
"""A Message record's header (opcode 0x05), packed: the record's data follows it."""
MESSAGE_HEADER_BYTES = MESSAGE_HEADER.itemsize  # 31
_COMPRESSION = b"zstd"
_ZSTD_LEVEL = -4  # a fast level: 9 % more than level 3 at 0.33x its CPU (docs/formats.md)
_NO_CRC = 0  # a chunk's CRC-32 field: MCAP's "not available"; zstd's checksum checks it


def message_records(channel_id: int, log_time_ns: np.ndarray, data: np.ndarray) -> np.ndarray:
    """(K, 31 + S) uint8 Message records (opcode 0x05) of one channel, publish time = log time.

    Args:
        channel_id: the channel of every message.
        log_time_ns: (K,) log times [ns].
        data: (K, S) uint8 serialized messages, all S bytes long.
    """
    k, size = data.shape
    rec = np.dtype([*MESSAGE_HEADER.descr, ("data", "u1", (size,))])
    out = np.empty(k, dtype=rec)
    out["op"] = Opcode.MESSAGE
    out["length"] = MESSAGE_HEADER_BYTES - 9 + size
    out["channel"] = channel_id
    out["sequence"] = 0
    out["log"] = log_time_ns
    out["publish"] = log_time_ns
    out["data"] = data
    return out.view(np.uint8).reshape(k, MESSAGE_HEADER_BYTES + size)


class BulkMcapWriter:
    """Writes an indexed, checksummed MCAP whose chunks the caller lays out.

    The file is laid out as mcap's own Writer lays it out: a header, zstd chunks (schemas
    and channels in the first), each followed by its message indexes, a data end (with the
    data section's CRC, which mcap's Writer leaves out by default), and a summary of
    schemas, channels, statistics and chunk indexes with summary offsets and a CRC-checked
    footer. A chunk's records are checked by its zstd frame's content checksum (XXH64),
    which every zstd decoder verifies as it decompresses, in place of the chunk's optional
    CRC-32 (0: none), which readers check only when asked to (mcap's reader by default
    does not): as cheap to write as no check (a CRC-32 of the records cost ~0.03 s of a
    600 s run's 196 MB), and always checked (docs/formats.md). Each chunk is compressed
    and written as it comes; finish() completes the file.
    """

    def __init__(self, out: IO[bytes], profile: str, library: str) -> None:
        self._out = out
        self._pos = 0
        self._crc = 0
        self._builder = RecordBuilder()
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._pending = b""  # schema and channel records not yet in a chunk
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata: list[Metadata] = []
        self._counts: dict[int, int] = {}
        self._times = (0, 0)
        self._messages = 0
        self._zstd = zstandard.ZstdCompressor(level=_ZSTD_LEVEL, write_checksum=True)
        self._write(MAGIC)
        Header(profile, library).write(self._builder)
        self._write(self._builder.end())

    def _write(self, data: bytes | memoryview) -> None:
        self._out.write(data)
        self._crc = crc32(data, self._crc)  # zlib's CRC-32, by ISA-L: 4-5x as fast
        self._pos += memoryview(data).nbytes

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema; returns its id (1, 2, ...)."""
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        schema.write(self._builder)
        self._pending += self._builder.end()
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """Register a channel; returns its id (1, 2, ...)."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata={},
        )
        self._channels.append(channel)
        channel.write(self._builder)
        self._pending += self._builder.end()
        return channel.id

    def add_metadata(self, name: str, metadata: dict[str, str]) -> None:
        """Add a Metadata record (written after the last chunk, indexed in the summary)."""
        self._metadata.append(Metadata(name=name, metadata=dict(metadata)))

    def write_chunk(
        self,
        payload: bytes | memoryview | np.ndarray,
        channel_ids: np.ndarray,
        log_times: np.ndarray,
        offsets: np.ndarray,
    ) -> None:
        """Write one chunk of message records and its message indexes.

        The chunk is compressed here, on the caller's thread, where its records are still
        in the core's cache: on a thread of its own, beside the caller laying out the next
        chunk, zstd took 0.195-0.209 s of CPU for a 600 s run's chunks, here 0.141 s (2
        rounds each, side by side; docs/bench.md).

        Args:
            payload: the Message records, back to back, in log-time order.
            channel_ids: (M,) channel of each message.
            log_times: (M,) log time of each message [ns].
            offsets: (M,) byte offset of each message record in payload, in any order
                (each channel's index entries are sorted by offset: _write_message_indexes).
        """
        if not len(offsets):
            return
        data = (payload.data if isinstance(payload, np.ndarray) else memoryview(payload)).cast("B")
        if self._pending:  # the first chunk starts with the schemas and channels, as mcap's
            offsets = offsets + len(self._pending)
            data = memoryview(self._pending + data)
            self._pending = b""
        compressed = self._zstd.compress(data)
        start, end = int(log_times.min()), int(log_times.max())
        head = struct.pack(
            "<BQQQQII",
            Opcode.CHUNK,
            8 + 8 + 8 + 4 + 4 + len(_COMPRESSION) + 8 + len(compressed),
            start,
            end,
            data.nbytes,
            _NO_CRC,
            len(_COMPRESSION),
        )
        head += _COMPRESSION + struct.pack("<Q", len(compressed))  # then the data: no copy
        chunk_offset = self._pos
        self._write(head)
        self._write(compressed)
        index_offsets, index_bytes = self._write_message_indexes(channel_ids, log_times, offsets)
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_offset,
                chunk_length=len(head) + len(compressed),
                message_index_offsets=index_offsets,
                message_index_length=index_bytes,
                compression=_COMPRESSION.decode(),
                compressed_size=len(compressed),
                uncompressed_size=data.nbytes,
            )
        )
        first = self._messages == 0
        self._times = (
            (start, end) if first else (min(self._times[0], start), max(self._times[1], end))
        )
        self._messages += len(offsets)

    def _write_message_indexes(
        self, channel_ids: np.ndarray, log_times: np.ndarray, offsets: np.ndarray
    ) -> tuple[dict[int, int], int]:
        """Message Index records (0x07), one per channel, entries in offset order."""
        # by channel, then offset: two stable sorts, each a merge or a radix sort here (the
        # offsets come nearly sorted; channel ids fit 16 bits, message_indexes checks them)
        by_offset = np.argsort(offsets, kind="stable")
        order = by_offset[np.argsort(channel_ids[by_offset].astype(np.uint16), kind="stable")]
        records, channels, starts, counts = message_indexes(channel_ids, log_times, offsets, order)
        begin = self._pos
        index_offsets = dict(zip(channels.tolist(), (begin + starts).tolist(), strict=True))
        for channel, n in zip(channels.tolist(), counts.tolist(), strict=True):
            self._counts[channel] = self._counts.get(channel, 0) + n
        self._write(records.data)
        return index_offsets, self._pos - begin

    def finish(self) -> None:
        """Write the data end, the summary and the footer (the stream is left open)."""
        if self._pending:
            raise ValueError("MCAP: schemas or channels registered but no chunk written")
        indexes: list[MetadataIndex] = []
        for meta in self._metadata:
            meta.write(self._builder)
            record = self._builder.end()
            indexes.append(MetadataIndex(offset=self._pos, length=len(record), name=meta.name))
            self._write(record)
        DataEnd(self._crc).write(self._builder)
        self._write(self._builder.end())
        summary_start = self._pos
        groups: list[tuple[Opcode, bytes]] = []
        for opcode, records in (
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [self._statistics()]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, indexes),
        ):
            if not records:
                continue
            for r in records:
                r.write(self._builder)
            groups.append((opcode, self._builder.end()))
        summary = b""
        for opcode, data in groups:
            SummaryOffset(opcode, summary_start + len(summary), len(data)).write(self._builder)
            summary += data
        offsets_start = summary_start + len(summary)
        summary += self._builder.end()
        crc = crc32(summary)
        crc = crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offsets_start), crc)
        Footer(summary_start, offsets_start, crc).write(self._builder)
        self._out.write(summary + self._builder.end() + MAGIC)

    def _statistics(self) -> Statistics:
        return Statistics(
            attachment_count=0,
            channel_count=len(self._channels),
            channel_message_counts=dict(sorted(self._counts.items())),
            chunk_count=len(self._chunk_indexes),
            message_count=self._messages,
            message_end_time=self._times[1],
            message_start_time=self._times[0],
            metadata_count=len(self._metadata),
            schema_count=len(self._schemas),
        )
