"""Real robot logs with one thing wrong, written by rosbags and the mcap library."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_typestore

from coordtool.core.kinematics import MobileManipulator
from tests.support.robotlogs import PLAIN, Session, messages

STORE = get_typestore(Stores.ROS2_HUMBLE)
Message = tuple[int, str, str, object]


def session_messages(session: Session, robot: MobileManipulator) -> list[Message]:
    """The plain shape's messages (arm and wheels on /joint_states, /odom, TwistStamped)."""
    return list(messages(session, robot, PLAIN, STORE))


def edit(msgs: list[Message], topic: str, index: int, change: Callable[[object], None]) -> None:
    """Apply change to the index-th message of a topic, in place."""
    on_topic = [m for m in msgs if m[1] == topic]
    change(on_topic[index][3])


def write_mcap(
    path: Path,
    msgs: Iterable[Message],
    *,
    index: bool = True,
    chunked: bool = True,
    profile: str = "ros2",
    statistics: bool = True,
    after: Callable[[McapWriter, int], None] | None = None,
) -> Path:
    """An MCAP file by the mcap library's writer, indexed or not, chunked or not.

    Args:
        after: called with the writer and the log time [ns] after each message, to add
            channels and messages of another kind.
    """
    with path.open("wb") as f:
        w = McapWriter(
            f,
            compression=CompressionType.ZSTD,
            use_chunking=chunked,
            index_types=IndexType.ALL if index else IndexType.NONE,
            use_summary_offsets=index,
            use_statistics=statistics,
            repeat_channels=index,
            repeat_schemas=index,
        )
        w.start(profile=profile, library="a robot's recorder")
        channels: dict[str, int] = {}
        for log, topic, msgtype, msg in msgs:
            if topic not in channels:
                text = STORE.generate_msgdef(msgtype, ros_version=2)[0]
                schema = w.register_schema(msgtype, "ros2msg", text.encode())
                channels[topic] = w.register_channel(topic, "cdr", schema)
            w.add_message(channels[topic], log, bytes(STORE.serialize_cdr(msg, msgtype)), log)
            if after is not None:
                after(w, log)
        w.finish()
    return path


def write_bag(
    path: Path, msgs: Iterable[Message], storage: StoragePlugin = StoragePlugin.SQLITE3
) -> Path:
    """A ROS 2 bag folder by rosbags' writer."""
    with Ros2Writer(path, version=9, storage_plugin=storage) as w:
        conns: dict[str, object] = {}
        for log, topic, msgtype, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=STORE)
            w.write(conns[topic], log, STORE.serialize_cdr(msg, msgtype))  # type: ignore[arg-type]
    return path
