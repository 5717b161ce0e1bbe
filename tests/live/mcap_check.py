"""Read a recorded MCAP back with CRC validation and decode every message (tests only)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROBOT_TOPICS = ("joint_states", "odom", "ee_pose", "ee_pose_desired")


def read_all(path: Path) -> dict[str, list[tuple[int, object]]]:
    """Every message, decoded, by topic: (log_time_ns, message); CRCs are checked."""
    out: dict[str, list[tuple[int, object]]] = defaultdict(list)
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None, "the file has no summary: not finished"
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out[channel.topic].append((message.log_time, decoded))
    return dict(out)


def twist_rows(messages: dict[str, list[tuple[int, object]]]) -> list[tuple[float, ...]]:
    """The /spacenav/twist messages as (vx, vy, vz, wx, wy, wz)."""
    return [
        (m.linear.x, m.linear.y, m.linear.z, m.angular.x, m.angular.y, m.angular.z)
        for _, m in messages["/spacenav/twist"]
    ]


def metadata(path: Path) -> dict[str, dict[str, str]]:
    """The MCAP metadata records, by name."""
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        return {m.name: dict(m.metadata) for m in reader.iter_metadata()}
