"""One sequential pass over any valid MCAP file (the mcap library's non-seeking reader)."""

from __future__ import annotations

import struct
from dataclasses import dataclass, replace
from pathlib import Path

import zstandard  # what the mcap library decompresses zstd chunks with (its dependency)
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, ChunkIndex, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from coordtool.errors import BadLogError
from coordtool.logs.series import LogFormat
from coordtool.logs.source import LogSource, detect_format, open_log

__all__ = ["McapScan", "TopicCount", "open_readable", "rescan", "scan_mcap"]

# What the mcap library and its decompressors raise on damaged input (lz4: RuntimeError;
# a length field beyond memory: MemoryError).
_SCAN_ERRORS: tuple[type[BaseException], ...] = (
    McapError,
    struct.error,
    ValueError,
    KeyError,
    IndexError,
    EOFError,
    OSError,
    MemoryError,
    RuntimeError,
    zstandard.ZstdError,
)

# A chunk claiming more than this once decompressed is refused, not allocated.
_MAX_CHUNK_BYTES = 1 << 30
_ROS2_SCHEMAS = ("ros2msg", "ros2idl")


@dataclass(frozen=True, slots=True)
class TopicCount:
    """One topic as the scan met it: messages counted, not taken from an index.

    Attributes:
        name: topic name.
        msgtype: its schema's name (e.g. ``geometry_msgs/msg/Twist``), "" without a schema.
        count: messages met.
        first_ns, last_ns: log time of its first and last message [ns]; None without any.
    """

    name: str
    msgtype: str
    count: int
    first_ns: int | None
    last_ns: int | None


@dataclass(frozen=True, slots=True)
class McapScan:
    """What a sequential pass found in an MCAP file.

    Attributes:
        profile: the header's profile ("ros2", "ros1", "" ...).
        topics: every channel's topic, sorted by name, with counted messages.
        indexed: whether the summary holds chunk indexes (what a seeking reader needs).
        chunked: whether messages are in chunks.
        lacking: why replay (rosbags, which reads indexed ROS 2 CDR files) cannot use it,
            one phrase each; empty when nothing is seen lacking.
    """

    profile: str
    topics: tuple[TopicCount, ...]
    indexed: bool
    chunked: bool
    lacking: tuple[str, ...]

    @property
    def message_count(self) -> int:
        """Messages met in the pass."""
        return sum(t.count for t in self.topics)


class _Tally:
    """Counts per channel while records stream past."""

    def __init__(self) -> None:
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.first: dict[int, int] = {}
        self.last: dict[int, int] = {}
        self.header: Header | None = None
        self.indexed = self.chunked = self.loose = False

    def take(self, record: object, in_chunk: bool) -> None:
        if isinstance(record, Message):
            cid = record.channel_id
            self.counts[cid] = self.counts.get(cid, 0) + 1
            self.first.setdefault(cid, record.log_time)
            self.first[cid] = min(self.first[cid], record.log_time)
            self.last[cid] = max(self.last.get(cid, record.log_time), record.log_time)
            self.loose |= not in_chunk
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Header):
            self.header = record
        elif isinstance(record, ChunkIndex):
            self.indexed = True


def _pass(path: Path) -> _Tally:
    tally = _Tally()
    size = path.stat().st_size
    with path.open("rb") as f:
        reader = StreamReader(f, emit_chunks=True, record_size_limit=size)
        for record in reader.records:
            if isinstance(record, Chunk):
                tally.chunked = True
                if record.uncompressed_size > _MAX_CHUNK_BYTES:
                    raise ValueError(
                        f"a chunk claims {record.uncompressed_size} bytes uncompressed"
                    )
                for inner in breakup_chunk(record):
                    tally.take(inner, True)
            else:
                tally.take(record, False)
    return tally


def _lacking(tally: _Tally) -> list[str]:
    profile = tally.header.profile if tally.header is not None else ""
    lacking = []
    if profile != "ros2":
        lacking.append(f"profile {profile!r}: replay reads ROS 2 logs (profile 'ros2')")
    encodings = sorted({c.message_encoding for c in tally.channels.values()} - {"cdr"})
    if encodings:
        lacking.append(f"message encoding {', '.join(encodings)}: replay reads CDR")
    schemas = {s.encoding for s in tally.schemas.values()} - set(_ROS2_SCHEMAS)
    if schemas:
        lacking.append(
            f"schema encoding {', '.join(sorted(schemas))}: replay reads ros2msg or ros2idl"
        )
    if tally.counts and not tally.indexed:
        lacking.append(
            "no chunk index in a summary section: replay reads indexed MCAP files (as "
            "ros2 bag record and coordtool write them); `mcap recover` rewrites one so"
        )
    elif tally.loose:
        lacking.append("messages outside chunks: replay reads chunked MCAP files")
    return lacking


def scan_mcap(path: Path) -> McapScan:
    """Read an MCAP file from start to end, counting messages per topic; decode nothing.

    Works on any valid MCAP (any profile and encoding, chunked or not, with or without
    indexes and statistics): for ``coordtool info`` to describe what replay cannot read.

    Raises:
        BadLogError: the file is no valid MCAP (truncated, damaged).
    """
    try:
        tally = _pass(path)
    except _SCAN_ERRORS as err:
        detail = " ".join(str(err).split()) or type(err).__name__
        raise BadLogError(f"{path}: damaged or not an MCAP file ({detail})") from err
    topics = []
    for cid, channel in tally.channels.items():
        schema = tally.schemas.get(channel.schema_id)
        topics.append(
            TopicCount(
                channel.topic,
                schema.name if schema is not None else "",
                tally.counts.get(cid, 0),
                tally.first.get(cid),
                tally.last.get(cid),
            )
        )
    merged: dict[str, TopicCount] = {}
    for t in topics:  # channels of one topic (several publishers) are one topic
        old = merged.get(t.name)
        if old is None:
            merged[t.name] = t
            continue
        firsts = [v for v in (old.first_ns, t.first_ns) if v is not None]
        lasts = [v for v in (old.last_ns, t.last_ns) if v is not None]
        merged[t.name] = TopicCount(
            t.name,
            old.msgtype or t.msgtype,
            old.count + t.count,
            min(firsts) if firsts else None,
            max(lasts) if lasts else None,
        )
    return McapScan(
        profile=tally.header.profile if tally.header is not None else "",
        topics=tuple(merged[n] for n in sorted(merged)),
        indexed=tally.indexed,
        chunked=tally.chunked,
        lacking=tuple(_lacking(tally)),
    )


def rescan(path: Path, fmt: LogFormat, error: BadLogError | None) -> McapScan | None:
    """The scan of an MCAP file the replay reader failed on (error) or found empty (None).

    Returns:
        The scan when the file is a valid MCAP holding messages (replay's reader cannot
        use it; ``lacking`` says why, the reader's error when nothing else is seen);
        None when it is no MCAP, or an empty one.

    Raises:
        BadLogError: the error given, when the scan fails too (the file is damaged).
    """
    if fmt is not LogFormat.MCAP:
        return None
    try:
        scan = scan_mcap(path)
    except BadLogError:
        if error is not None:
            raise error from None
        raise
    if error is None and not scan.message_count:
        return None
    if not scan.lacking:
        why = "its reader found no messages" if error is None else str(error)
        scan = replace(scan, lacking=(f"replay's reader (rosbags) cannot read it: {why}",))
    return scan


def open_readable(path: Path) -> LogSource | McapScan:
    """The log open for reading, or the scan of a valid MCAP file its reader cannot use.

    Raises:
        BadLogError: the path is no log, or the log is damaged.
    """
    try:
        log = open_log(path)
    except BadLogError as err:
        scan = rescan(path, detect_format(path), err)
        if scan is None:
            raise
        return scan
    if log.message_count == 0:
        scan = rescan(log.path, log.format, None)
        if scan is not None:  # the reader sees nothing in a file that holds messages
            log.close()
            return scan
    return log
