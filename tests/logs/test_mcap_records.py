"""BulkMcapWriter: caller-made chunks give a file mcap reads, every index and CRC right."""

from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, ChunkIndex, DataEnd, Footer, MessageIndex
from mcap.stream_reader import StreamReader

from coordtool.logs.mcap_records import BulkMcapWriter, message_records


def _chunk(
    channels: list[int], times: list[int], sizes: list[int]
) -> tuple[bytes, np.ndarray, np.ndarray, np.ndarray]:
    """A payload of messages (channel, time, size bytes of value time) and its index arrays."""
    records = [
        message_records(c, np.array([t]), np.full((1, n), t % 251, dtype=np.uint8))
        for c, t, n in zip(channels, times, sizes, strict=True)
    ]
    offsets = np.cumsum([0] + [r.shape[1] for r in records[:-1]])
    payload = b"".join(r.tobytes() for r in records)
    return payload, np.array(channels), np.array(times, dtype=np.int64), offsets


@pytest.fixture
def written(tmp_path: Path) -> Path:
    path = tmp_path / "bulk.mcap"
    with path.open("wb") as f:
        writer = BulkMcapWriter(f, profile="ros2", library="test")
        schema = writer.add_schema("std_msgs/msg/String", "ros2msg", b"string data")
        a = writer.add_channel("/a", "cdr", schema)
        b = writer.add_channel("/b", "cdr", schema)
        writer.write_chunk(*_chunk([a, b, a], [10, 10, 20], [3, 5, 3]))
        writer.write_chunk(*_chunk([b, b], [30, 40], [5, 7]))
        writer.finish()
    return path


def test_messages_statistics_and_summary(written: Path) -> None:
    with written.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        got = [
            (ch.topic, m.log_time, m.publish_time, bytes(m.data))
            for _, ch, m in reader.iter_messages(log_time_order=True)
        ]
        summary = reader.get_summary()
        header = reader.get_header()
    assert got == [
        ("/a", 10, 10, bytes([10] * 3)),
        ("/b", 10, 10, bytes([10] * 5)),
        ("/a", 20, 20, bytes([20] * 3)),
        ("/b", 30, 30, bytes([30] * 5)),
        ("/b", 40, 40, bytes([40] * 7)),
    ]
    assert (header.profile, header.library) == ("ros2", "test")
    assert summary is not None and summary.statistics is not None
    stats = summary.statistics
    assert (stats.message_count, stats.chunk_count, stats.schema_count) == (5, 2, 1)
    assert (stats.message_start_time, stats.message_end_time) == (10, 40)
    assert dict(stats.channel_message_counts) == {1: 2, 2: 3}
    assert [c.topic for c in summary.channels.values()] == ["/a", "/b"]


def test_data_section_footer_and_message_indexes(written: Path) -> None:
    data = written.read_bytes()
    records = list(StreamReader(str(written), validate_crcs=True).records)  # data section CRC
    assert any(isinstance(r, DataEnd) and r.data_section_crc for r in records)
    footer = next(r for r in records if isinstance(r, Footer))
    prefix = struct.pack("<BQQQ", 0x02, 20, footer.summary_start, footer.summary_offset_start)
    summary = data[footer.summary_start : len(data) - 8 - 29]
    assert zlib.crc32(prefix, zlib.crc32(summary)) == footer.summary_crc
    chunk_indexes = [r for r in records if isinstance(r, ChunkIndex)]
    assert [set(ci.message_index_offsets) for ci in chunk_indexes] == [{1, 2}, {2}]
    assert sum(isinstance(r, MessageIndex) for r in records) == 3
    for ci in chunk_indexes:
        assert data[ci.chunk_start_offset] == 0x06
        chunk = Chunk.read(ReadDataStream(io.BytesIO(data[ci.chunk_start_offset + 9 :])))
        assert ci.chunk_length == 9 + struct.unpack_from("<Q", data, ci.chunk_start_offset + 1)[0]
        raw = zstandard.decompress(chunk.data)
        assert len(raw) == chunk.uncompressed_size
        # checked by zstd's content checksum, which every decoder verifies, not a CRC-32
        assert chunk.uncompressed_crc == 0
        assert zstandard.get_frame_parameters(chunk.data).has_checksum
        for channel, at in ci.message_index_offsets.items():
            opcode, length, cid, n = struct.unpack_from("<BQHI", data, at)
            entries = np.frombuffer(data, "<u8", n // 8, at + 15).reshape(-1, 2)
            assert (opcode, cid, length) == (0x07, channel, 6 + n)
            for log_time, offset in entries.tolist():
                op, _, ch, _, t = struct.unpack_from("<BQHIQ", raw, offset)
                assert (op, ch, t) == (0x05, channel, log_time)
