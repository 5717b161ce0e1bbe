"""Robot logs: read MCAP files and ROS 1/2 bags into typed arrays, write runs as MCAP.

Names are imported from their modules when first used, so that writing a run (the MCAP
writer) does not import the log readers and rosbags.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from coordtool.logs.decoders import JoyScale
    from coordtool.logs.info import LogSummary, TopicSummary, describe_log
    from coordtool.logs.mcap_writer import write_trace_log
    from coordtool.logs.options import (
        DEFAULT_ARM_JOINTS,
        DEFAULT_BASE_FRAME,
        DEFAULT_WHEEL_JOINTS,
        ReadOptions,
    )
    from coordtool.logs.reader import read_joint_states, read_recording
    from coordtool.logs.series import (
        BasePoseSeries,
        JointSeries,
        LogFormat,
        PoseSeries,
        Recording,
        TimeSource,
        TwistSeries,
    )
    from coordtool.logs.source import LogSource, TopicInfo, open_log
    from coordtool.logs.topics import BaseFrom, Role, TopicChoice, select_topic

_MODULES: dict[str, str] = {
    "JoyScale": "coordtool.logs.decoders",
    "LogSummary": "coordtool.logs.info",
    "TopicSummary": "coordtool.logs.info",
    "describe_log": "coordtool.logs.info",
    "write_trace_log": "coordtool.logs.mcap_writer",
    "DEFAULT_ARM_JOINTS": "coordtool.logs.options",
    "DEFAULT_BASE_FRAME": "coordtool.logs.options",
    "DEFAULT_WHEEL_JOINTS": "coordtool.logs.options",
    "ReadOptions": "coordtool.logs.options",
    "read_joint_states": "coordtool.logs.reader",
    "read_recording": "coordtool.logs.reader",
    "BasePoseSeries": "coordtool.logs.series",
    "JointSeries": "coordtool.logs.series",
    "LogFormat": "coordtool.logs.series",
    "PoseSeries": "coordtool.logs.series",
    "Recording": "coordtool.logs.series",
    "TimeSource": "coordtool.logs.series",
    "TwistSeries": "coordtool.logs.series",
    "LogSource": "coordtool.logs.source",
    "TopicInfo": "coordtool.logs.source",
    "open_log": "coordtool.logs.source",
    "BaseFrom": "coordtool.logs.topics",
    "Role": "coordtool.logs.topics",
    "TopicChoice": "coordtool.logs.topics",
    "select_topic": "coordtool.logs.topics",
}
"""Each public name's module."""


def __getattr__(name: str) -> object:
    """Import a public name's module on first use (PEP 562)."""
    module = _MODULES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


__all__ = [
    "DEFAULT_ARM_JOINTS",
    "DEFAULT_BASE_FRAME",
    "DEFAULT_WHEEL_JOINTS",
    "BaseFrom",
    "BasePoseSeries",
    "JointSeries",
    "JoyScale",
    "LogFormat",
    "LogSource",
    "LogSummary",
    "PoseSeries",
    "ReadOptions",
    "Recording",
    "Role",
    "TimeSource",
    "TopicChoice",
    "TopicInfo",
    "TopicSummary",
    "TwistSeries",
    "describe_log",
    "open_log",
    "read_joint_states",
    "read_recording",
    "select_topic",
    "write_trace_log",
]
