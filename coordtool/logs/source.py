"""Open an MCAP file, a ROS 1 bag or a ROS 2 bag folder through rosbags' AnyReader."""

from __future__ import annotations

import os
import sqlite3
import stat
import struct
import tempfile
from collections.abc import Callable, Collection, Iterator, Mapping
from contextlib import AbstractContextManager, ExitStack
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection
from rosbags.rosbag1 import ReaderError as Ros1ReaderError
from rosbags.rosbag2 import ReaderError as Ros2ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import TypesysError, get_typestore

from coordtool.errors import BadLogError
from coordtool.logs.rosmsg import DEFAULT_TYPESTORE
from coordtool.logs.series import LogFormat

try:  # the zstd module rosbags decompresses chunks with
    from compression.zstd import ZstdError
except ImportError:
    from backports.zstd import ZstdError

from apsw import Error as ApswError  # rosbags reads ROS 2 .db3 files through apsw

__all__ = ["DEFAULT_TYPESTORE", "LogSource", "TopicInfo", "detect_format", "open_log"]


_MCAP_MAGIC = b"\x89MCAP0\r\n"
_ROS1_MAGIC = b"#ROSBAG V2.0\n"

# What rosbags, its decompressors (lz4 raises RuntimeError) and the standard library raise
# on damaged input, as seen on truncated, corrupted and random files; anything else is a
# bug in coordtool and keeps its traceback.
_LIBRARY_ERRORS = (
    AnyReaderError,
    Ros1ReaderError,
    Ros2ReaderError,
    ZstdError,
    RuntimeError,
    SerdeError,
    TypesysError,
    struct.error,
    EOFError,
    OSError,
    ValueError,
    KeyError,
    IndexError,
    AssertionError,
    TypeError,  # rosbags on an MCAP that is only its magic: ord() of an empty string
    MemoryError,  # rosbags reads a record of the length the file claims, whatever it is
    OverflowError,
    ApswError,  # a .db3 with changed bytes: apsw.CorruptError while iterating
    sqlite3.Error,
)


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """One topic of a log.

    Attributes:
        name: topic name, e.g. ``/spacenav/twist``.
        msgtype: ROS 2 style type name, e.g. ``geometry_msgs/msg/Twist``.
        count: number of messages, from the log's index.
    """

    name: str
    msgtype: str
    count: int


def _head(path: Path, size: int) -> bytes:
    with path.open("rb") as f:
        return f.read(size)


def _kind(path: Path) -> str:
    """What a non-regular file is ('a FIFO', 'a device', ...); '' for a regular file."""
    mode = path.stat().st_mode
    if stat.S_ISREG(mode):
        return ""
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a file"


def _reader_path(path: Path, fmt: LogFormat, stack: ExitStack) -> Path:
    """The path to hand rosbags, which knows a file's format by its exact suffix.

    A file named ``upper.MCAP`` is read through a symbolic link ``upper.mcap`` in a
    temporary folder, removed when the log is closed.
    """
    wanted = {LogFormat.MCAP: ".mcap", LogFormat.ROS1_BAG: ".bag"}.get(fmt)
    if wanted is None or path.suffix == wanted:
        return path
    folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="coordtool-log-")))
    link = folder / f"{path.stem}{wanted}"
    os.symlink(path.resolve(), link)
    return link


def detect_format(path: Path) -> LogFormat:
    """The container format of a log, by its magic bytes (or metadata.yaml for folders).

    Raises:
        BadLogError: the path does not exist or is no log coordtool reads.
    """
    if not path.exists():
        raise BadLogError(f"{path}: no such file or folder; expected an .mcap, .bag or bag folder")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise BadLogError(f"{path}: folder has no metadata.yaml; expected a ROS 2 bag folder")
        return LogFormat.ROS2_BAG
    kind = _kind(path)
    if kind:  # opening a FIFO or a device would block or read forever
        raise BadLogError(
            f"{path}: is {kind}, not a regular file; expected an .mcap file, a ROS 1 .bag "
            "or a ROS 2 bag folder"
        )
    try:
        head = _head(path, 16)
    except OSError as err:
        raise BadLogError(f"{path}: cannot be read ({err.strerror})") from err
    if not head:
        raise BadLogError(f"{path}: file is empty; expected an MCAP file or a ROS 1 bag")
    if head.startswith(_MCAP_MAGIC):
        if path.suffix.lower() != ".mcap":
            raise BadLogError(f"{path}: an MCAP file must be named *.mcap to be read")
        return LogFormat.MCAP
    if head.startswith(_ROS1_MAGIC):
        if path.suffix.lower() != ".bag":
            raise BadLogError(f"{path}: a ROS 1 bag must be named *.bag to be read")
        return LogFormat.ROS1_BAG
    raise BadLogError(
        f"{path}: starts with {head[:8]!r}, not with the MCAP or ROS 1 bag magic; "
        "expected an .mcap file, a ROS 1 .bag or a ROS 2 bag folder"
    )


class LogSource(AbstractContextManager["LogSource"]):
    """An open log: its topics and a single pass over its messages.

    Library errors of rosbags are turned into BadLogError naming the file.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.format = detect_format(path)
        self._stack = ExitStack()
        try:
            where = _reader_path(path, self.format, self._stack)
            self._reader = AnyReader([where], default_typestore=get_typestore(DEFAULT_TYPESTORE))
            self._reader.open()
        except _LIBRARY_ERRORS as err:
            self._stack.close()
            raise self._error(err) from err
        self._by_topic: dict[str, list[Connection]] = {}
        for conn in self._reader.connections:
            if not isinstance(conn.topic, str) or not isinstance(conn.msgtype, str):
                self.close()
                raise BadLogError(
                    f"{path}: a topic of the log has no name or type ({conn.topic!r}, "
                    f"{conn.msgtype!r}); damaged or not {self._what}"
                )
            self._by_topic.setdefault(conn.topic, []).append(conn)

    @property
    def _what(self) -> str:
        return {
            LogFormat.MCAP: "an MCAP file",
            LogFormat.ROS1_BAG: "a ROS 1 bag",
            LogFormat.ROS2_BAG: "a ROS 2 bag folder",
        }[self.format]

    def _error(self, err: BaseException) -> BadLogError:
        what = self._what
        detail = " ".join(str(a) for a in err.args) or type(err).__name__
        detail = " ".join(detail.split())[:500]
        return BadLogError(f"{self.path}: damaged or not {what} ({detail})")

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc_val: BaseException | None,
        exc_tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Release the file handles."""
        try:
            if self._reader.stack is not None:
                self._reader.close()
        finally:
            self._stack.close()

    @property
    def topics(self) -> tuple[TopicInfo, ...]:
        """Every topic with its type and message count, sorted by name."""
        out = []
        for name in sorted(self._by_topic):
            conns = self._by_topic[name]
            counts = (c.msgcount if isinstance(c.msgcount, int) else 0 for c in conns)
            out.append(TopicInfo(name, conns[0].msgtype, sum(counts)))
        return tuple(out)

    @property
    def message_count(self) -> int:
        """Number of messages in the log, from its index: a hint (a count that is no
        integer, as in a damaged metadata.yaml, counts as 0)."""
        return sum(t.count for t in self.topics)

    @property
    def time_range_ns(self) -> tuple[int, int]:
        """Log time [ns] of the first and of the last message."""
        return int(self._reader.start_time), int(self._reader.end_time) - 1

    def deserializer(self, msgtype: str) -> Callable[[bytes | memoryview], object]:
        """A function raw bytes -> message object, for one message type."""
        store = self._reader.typestore
        if self._reader.is2:
            return lambda raw: store.deserialize_cdr(raw, msgtype)
        return lambda raw: store.deserialize_ros1(raw, msgtype)

    @property
    def is_cdr(self) -> bool:
        """Whether messages are CDR (ROS 2, MCAP) rather than ROS 1 serialized."""
        return self.format is not LogFormat.ROS1_BAG

    def feed(
        self,
        handlers: Mapping[str, Callable[[bytes | memoryview, int], None]],
        on_any: Callable[[str, int], None] | None = None,
    ) -> None:
        """One pass over the log in log-time order, raw bytes to a handler per topic.

        Args:
            handlers: topic -> handler(raw bytes, log time [ns]).
            on_any: called with (topic, log time [ns]) for every message of every topic;
                when given, the whole log is read, else only the handlers' topics.

        Raises:
            BadLogError: the log is damaged (also when a handler meets bytes it cannot parse).
        """
        conns = [] if on_any else [c for t in handlers for c in self._by_topic.get(t, [])]
        if not conns and not on_any:
            return
        try:
            for conn, log_ns, raw in self._reader.messages(connections=conns):
                if on_any is not None:
                    on_any(conn.topic, log_ns)
                handler = handlers.get(conn.topic)
                if handler is not None:
                    handler(raw, log_ns)
        except _LIBRARY_ERRORS as err:
            raise self._error(err) from err

    def first_message(self, topic: str) -> object | None:
        """The first decoded message of a topic in log order, None when it has none."""
        for _, _, msg in self.messages([topic]):
            return msg
        return None

    def messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, object]]:
        """(topic, log time [ns], decoded message) of every message on topics, in log order."""
        decode = {t: self.deserializer(self._by_topic[t][0].msgtype) for t in topics}
        conns = [c for t in topics for c in self._by_topic.get(t, [])]
        if not conns:
            return
        try:
            for conn, log_ns, raw in self._reader.messages(connections=conns):
                yield conn.topic, log_ns, decode[conn.topic](raw)
        except _LIBRARY_ERRORS as err:
            raise self._error(err) from err


def open_log(path: str | Path) -> LogSource:
    """Open a log for reading; use it as a context manager.

    Args:
        path: an ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag folder (sqlite3 or mcap).

    Raises:
        BadLogError: the path is no log, or the log is damaged.
    """
    return LogSource(Path(path))
