"""Live recording from a SpaceMouse through spacenavd: `coordtool record`."""

from coordtool.live.buttons import BlockButtons, ButtonMode, ButtonSettings
from coordtool.live.clock import Clock, MonotonicClock
from coordtool.live.display import status_line, summary_lines
from coordtool.live.mapping import AxisMapper, SpacenavMapping, normalised_axes
from coordtool.live.protocol import (
    DEFAULT_SOCKET,
    ButtonEvent,
    EventType,
    MotionEvent,
    SpacenavClient,
    SpacenavUnavailableError,
    decode_event,
    encode_event,
)
from coordtool.live.record import RecordOptions, record_to_mcap, socket_path
from coordtool.live.recording import ControllerStatus, JoySample, LiveRecording, LiveStatus
from coordtool.live.session import RecordSession, StopReason
from coordtool.live.settings import RecordSettings, load_record_settings, record_controllers
from coordtool.live.timing import TimingStats

__all__ = [
    "DEFAULT_SOCKET",
    "AxisMapper",
    "BlockButtons",
    "ButtonEvent",
    "ButtonMode",
    "ButtonSettings",
    "Clock",
    "ControllerStatus",
    "EventType",
    "JoySample",
    "LiveRecording",
    "LiveStatus",
    "MonotonicClock",
    "MotionEvent",
    "RecordOptions",
    "RecordSession",
    "RecordSettings",
    "SpacenavClient",
    "SpacenavMapping",
    "SpacenavUnavailableError",
    "StopReason",
    "TimingStats",
    "decode_event",
    "encode_event",
    "load_record_settings",
    "normalised_axes",
    "record_controllers",
    "record_to_mcap",
    "socket_path",
    "status_line",
    "summary_lines",
]
