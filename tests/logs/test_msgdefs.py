"""The message definitions coordtool embeds are those of rosbags' ROS 2 (Humble) store."""

from __future__ import annotations

from rosbags.typesys import get_typestore

from coordtool.logs.msgdefs import MESSAGE_DEFINITIONS
from coordtool.logs.rosmsg import DEFAULT_TYPESTORE, WRITTEN_TYPES


def test_every_written_type_is_rosbags_definition() -> None:
    store = get_typestore(DEFAULT_TYPESTORE)
    assert tuple(MESSAGE_DEFINITIONS) == WRITTEN_TYPES
    for msgtype, text in MESSAGE_DEFINITIONS.items():
        assert text == store.generate_msgdef(msgtype, ros_version=2)[0], msgtype
