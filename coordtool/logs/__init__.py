"""Robot logs: read MCAP files and ROS 1/2 bags into typed arrays, write runs as MCAP."""

from coordtool.logs.decoders import JoyScale
from coordtool.logs.info import LogSummary, TopicSummary, describe_log
from coordtool.logs.mcap_writer import write_trace_log
from coordtool.logs.reader import (
    DEFAULT_ARM_JOINTS,
    DEFAULT_WHEEL_JOINTS,
    ReadOptions,
    read_joint_states,
    read_recording,
)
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

__all__ = [
    "DEFAULT_ARM_JOINTS",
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
