"""Write a live recording: the run log of write_run_log plus the device's /spacenav/joy."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import IO, TYPE_CHECKING

from mcap.reader import make_reader
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2._dynamic import serialize_dynamic  # mcap_ros2's own CDR encoder factory

from coordtool.atomic import atomic_open, temp_sibling
from coordtool.logs.mcap_writer import write_run_log
from coordtool.logs.rosmsg import header, message_definition

if TYPE_CHECKING:
    import pandas as pd

    from coordtool.core.commands import CommandStream
    from coordtool.core.kinematics import MobileManipulator

__all__ = ["JOY_TOPIC", "JoyMessage", "write_live_log"]

JOY_TOPIC = "/spacenav/joy"
JOY_TYPE = "sensor_msgs/msg/Joy"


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


def write_live_log(
    path: str | Path,
    robot: MobileManipulator,
    timeseries: pd.DataFrame,
    commands: CommandStream,
    joy: Sequence[JoyMessage],
    *,
    t0_ns: int = 0,
    metadata: Mapping[str, Mapping[str, str]] = MappingProxyType({}),
) -> Path:
    """Write a live recording as one ROS 2 MCAP, atomically.

    The file holds exactly what write_run_log writes for the run (``/spacenav/twist`` and
    the robot topics), with ``/spacenav/joy`` (sensor_msgs/Joy) merged in time order.

    Args:
        path: the .mcap file to write.
        robot: the simulated robot.
        timeseries: the run's rows (DESIGN.md), one per controller per step.
        commands: the twists commanded, one per step.
        joy: the device's states, in time order.
        t0_ns: time [ns] of t = 0.
        metadata: MCAP metadata records to add, name -> string map.

    Returns:
        The path written.
    """
    path = Path(path)
    run_tmp = temp_sibling(path)
    try:
        write_run_log(run_tmp, robot, timeseries, commands, t0_ns=t0_ns)
        with run_tmp.open("rb") as src, atomic_open(path) as dst:
            _merge_joy(src, dst, joy, metadata)
    finally:
        run_tmp.unlink(missing_ok=True)
    return path


def _merge_joy(
    src: IO[bytes],
    dst: IO[bytes],
    joy: Sequence[JoyMessage],
    metadata: Mapping[str, Mapping[str, str]],
) -> None:
    """Copy every record of src into dst (bytes unchanged) with the Joy messages merged."""
    reader = make_reader(src, validate_crcs=True)
    head = reader.get_header()
    writer = McapWriter(dst, compression=CompressionType.ZSTD, enable_crcs=True)
    writer.start(profile=head.profile, library=head.library)
    msgdef = message_definition(JOY_TYPE)
    encode = serialize_dynamic(JOY_TYPE, msgdef)[JOY_TYPE]
    joy_schema = writer.register_schema(JOY_TYPE, SchemaEncoding.ROS2, msgdef.encode())
    joy_channel = writer.register_channel(JOY_TOPIC, MessageEncoding.CDR, joy_schema)
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    pending = _joy_records(joy, encode)
    nxt = next(pending, None)
    # write_run_log writes in time order; reading in file order is ~40 % faster.
    for schema, channel, message in reader.iter_messages(log_time_order=False):
        while nxt is not None and nxt[0] <= message.log_time:
            writer.add_message(joy_channel, nxt[0], nxt[1], nxt[0])
            nxt = next(pending, None)
        if channel.id not in channels:
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(
                    schema.name, schema.encoding, schema.data
                )
            channels[channel.id] = writer.register_channel(
                channel.topic,
                channel.message_encoding,
                0 if schema is None else schemas[schema.id],
                dict(channel.metadata),
            )
        writer.add_message(
            channels[channel.id],
            message.log_time,
            message.data,
            message.publish_time,
            message.sequence,
        )
    while nxt is not None:
        writer.add_message(joy_channel, nxt[0], nxt[1], nxt[0])
        nxt = next(pending, None)
    for meta in reader.iter_metadata():
        writer.add_metadata(meta.name, dict(meta.metadata))
    for name, values in metadata.items():
        writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})
    for att in reader.iter_attachments():
        writer.add_attachment(att.create_time, att.log_time, att.name, att.media_type, att.data)
    writer.finish()


def _joy_records(joy: Sequence[JoyMessage], encode: object) -> Iterator[tuple[int, bytes]]:
    for j in joy:
        msg = {
            "header": header(j.t_ns, ""),
            "axes": [float(a) for a in j.axes],
            "buttons": [int(b) for b in j.buttons],
        }
        yield j.t_ns, encode(msg)  # type: ignore[operator]
