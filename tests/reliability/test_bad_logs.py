"""Each kind of bad or unusual log of issue 15, on real files: described, or one error line."""

from __future__ import annotations

import os
import re
import struct
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from coordtool.core.kinematics import MobileManipulator
from coordtool.logs import describe_log, read_recording
from tests.reliability.logfiles import edit, session_messages, write_bag, write_mcap
from tests.support.cli import assert_one_line_error, run_cli
from tests.support.robotlogs import Session, simulate_session


@pytest.fixture(scope="module")
def session(robot: MobileManipulator) -> Session:
    return simulate_session(robot, duration_s=3.0, block=None)


@pytest.fixture
def msgs(session: Session, robot: MobileManipulator) -> list:
    return session_messages(session, robot)


def _replay(log: Path, tmp_path: Path, *fragments: str) -> str:
    out = tmp_path / "out"
    line = assert_one_line_error(run_cli("replay", log, "--out", out, in_process=True), *fragments)
    assert not out.exists()
    return line


def _info_ok(log: Path) -> str:
    result = run_cli("info", log, in_process=True)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    return result.stdout


def test_the_good_log_replays(tmp_path: Path, msgs: list) -> None:
    # the baseline every case below differs from in one thing
    log = write_mcap(tmp_path / "good.mcap", msgs)
    assert "replay: everything it needs is here" in _info_ok(log)
    result = run_cli("replay", log, "--out", tmp_path / "out", in_process=True)
    assert result.returncode == 0, result.stderr


def test_an_mcap_of_only_its_magic_is_one_line(tmp_path: Path) -> None:
    log = tmp_path / "magic.mcap"
    log.write_bytes(b"\x89MCAP0\r\n")
    assert_one_line_error(run_cli("info", log, in_process=True), str(log), "MCAP")


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_fifo_or_device_is_refused_without_opening_it(tmp_path: Path, kind: str) -> None:
    log = tmp_path / "f.mcap"
    if kind == "fifo":
        os.mkfifo(log)
    else:
        log = Path("/dev/zero")
    started = time.monotonic()
    for command in (("info", log), ("replay", log, "--out", tmp_path / "o")):
        assert_one_line_error(run_cli(*command, timeout=60), str(log), "not a regular file")
    assert time.monotonic() - started < 60


def test_an_upper_case_extension_is_read(tmp_path: Path, msgs: list) -> None:
    log = write_mcap(tmp_path / "upper.MCAP", msgs)
    assert "replay: everything it needs is here" in _info_ok(log)
    assert read_recording(log).commands.twist.shape[0] > 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ["upper.MCAP"]


def _patch_statistics(path: Path, count: int) -> None:
    """Set every count of the Statistics record to `count` (the summary CRC cleared)."""
    data = bytearray(path.read_bytes())
    footer = len(data) - 8 - (1 + 8 + 8 + 8 + 4)
    assert data[footer] == 0x02
    summary_start = struct.unpack_from("<Q", data, footer + 9)[0]
    struct.pack_into("<I", data, footer + 25, 0)  # summary CRC 0: not checked
    at = summary_start
    while at < footer:
        opcode, length = data[at], struct.unpack_from("<Q", data, at + 1)[0]
        if opcode == 0x0B:  # Statistics
            body = at + 9
            struct.pack_into("<Q", data, body, count)
            maplen_at = body + 8 + 2 + 4 + 4 + 4 + 4 + 8 + 8
            maplen = struct.unpack_from("<I", data, maplen_at)[0]
            for entry in range(maplen_at + 4, maplen_at + 4 + maplen, 10):
                struct.pack_into("<Q", data, entry + 2, count)
        at += 9 + length
    path.write_bytes(bytes(data))


def test_index_counts_are_hints_never_buffer_sizes(tmp_path: Path, msgs: list) -> None:
    log = write_mcap(tmp_path / "huge.mcap", msgs)
    _patch_statistics(log, 2**40)
    summary = describe_log(log)
    real = {t: sum(1 for m in msgs if m[1] == t) for t in {m[1] for m in msgs}}
    assert {t.name: t.count for t in summary.topics} == real  # counted, not the index's
    assert summary.message_count == len(msgs)
    assert read_recording(log).arm is not None
    bag = write_bag(tmp_path / "bag", msgs, StoragePlugin.MCAP)
    meta = bag / "metadata.yaml"
    meta.write_text(re.sub(r"message_count: \d+", "message_count: 1000000000000", meta.read_text()))
    summary = describe_log(bag)
    assert summary.message_count == len(msgs)
    assert {t.name: t.count for t in summary.topics} == real
    assert read_recording(bag).commands.twist.shape[0] == real["/spacenav/twist"]


@pytest.mark.parametrize("index", [True, False])
@pytest.mark.parametrize("chunked", [True, False])
@pytest.mark.parametrize("statistics", [True, False])
def test_every_layout_of_the_official_writer_is_read(
    tmp_path: Path, msgs: list, index: bool, chunked: bool, statistics: bool
) -> None:
    log = write_mcap(tmp_path / "v.mcap", msgs, index=index, chunked=chunked, statistics=statistics)
    out = _info_ok(log)
    assert f"{len(msgs)} messages" in out
    for topic in ("/joint_states", "/odom", "/spacenav/twist"):
        count = sum(1 for m in msgs if m[1] == topic)
        assert re.search(rf"{re.escape(topic)}\s.*\s{count}\s", out), (topic, out)
    assert "replay: everything it needs is here" in out
    assert read_recording(log).commands.twist.shape[0] == sum(
        1 for m in msgs if m[1] == "/spacenav/twist"
    )


def test_another_profile_is_described_and_replay_says_why_not(tmp_path: Path, msgs: list) -> None:
    log = write_mcap(tmp_path / "other.mcap", msgs, profile="")
    out = _info_ok(log)
    assert f"{len(msgs)} messages" in out and "profile ''" in out
    _replay(log, tmp_path, str(log), "cannot replay it", "profile ''")


def test_an_mcap_of_json_messages_is_described(tmp_path: Path) -> None:
    from mcap.writer import Writer

    log = tmp_path / "json.mcap"
    with log.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="conformance-like")
        schema = w.register_schema("Point", "jsonschema", b'{"type": "object"}')
        channel = w.register_channel("/points", "json", schema)
        for k in range(5):
            w.add_message(channel, k * 10**8, b'{"x": 1}', k * 10**8)
        w.finish()
    out = _info_ok(log)
    assert "/points" in out and "message encoding json" in out
    _replay(log, tmp_path, "cannot replay it", "json")


_EVENT = "example_interfaces/srv/AddTwoInts_Event"
# the definition `ros2 bag record` of Jazzy embeds for a service's event topic
_EVENT_SCHEMA = """service_msgs/ServiceEventInfo info
AddTwoInts_Request[<=1] request
AddTwoInts_Response[<=1] response
================================================================================
MSG: service_msgs/ServiceEventInfo
uint8 REQUEST_SENT = 0
uint8 REQUEST_RECEIVED = 1
uint8 RESPONSE_SENT = 2
uint8 RESPONSE_RECEIVED = 3
uint8 event_type
builtin_interfaces/Time stamp
char[16] client_gid
int64 sequence_number
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: example_interfaces/AddTwoInts_Request
int64 a
int64 b
================================================================================
MSG: example_interfaces/AddTwoInts_Response
int64 sum
"""


def _service_event() -> bytes:
    """One AddTwoInts request event, CDR-serialised by rosbags with the Jazzy types."""

    def srv(value: object) -> object:  # rosbags names parsed types pkg/srv/msg/Name
        if isinstance(value, str):
            return value.replace("/srv/msg/", "/srv/")
        if isinstance(value, tuple | list):
            return type(value)(srv(v) for v in value)
        return value

    store = get_typestore(Stores.ROS2_JAZZY)
    pkg = "example_interfaces/srv/AddTwoInts"
    types = {
        **get_types_from_msg("int64 a\nint64 b", f"{pkg}_Request"),
        **get_types_from_msg("int64 sum", f"{pkg}_Response"),
        **get_types_from_msg(
            f"service_msgs/msg/ServiceEventInfo info\n{pkg}_Request[<=1] request\n"
            f"{pkg}_Response[<=1] response",
            _EVENT,
        ),
    }
    store.register({srv(k): srv(v) for k, v in types.items()})
    T = store.types
    info = T["service_msgs/msg/ServiceEventInfo"](
        event_type=0,
        stamp=T["builtin_interfaces/msg/Time"](sec=1_700_000_001, nanosec=0),
        client_gid=np.zeros(16, np.uint8),
        sequence_number=1,
    )
    event = T[_EVENT](info=info, request=[T[f"{pkg}_Request"](a=1, b=2)], response=[])
    return bytes(store.serialize_cdr(event, _EVENT))


def test_a_jazzy_log_with_service_events_is_described_and_replays(
    tmp_path: Path, msgs: list
) -> None:
    raw = _service_event()

    def service_event(w: McapWriter, log_ns: int) -> None:
        if log_ns == msgs[5][0]:  # one call of the service among the robot's messages
            schema = w.register_schema(_EVENT, "ros2msg", _EVENT_SCHEMA.encode())
            channel = w.register_channel("/add_two_ints/_service_event", "cdr", schema)
            w.add_message(channel, log_ns, raw, log_ns)

    log = write_mcap(tmp_path / "jazzy.mcap", msgs, after=service_event)
    out = _info_ok(log)
    assert "/add_two_ints/_service_event" in out and "AddTwoInts_Event" in out
    assert "replay: everything it needs is here" in out
    result = run_cli("replay", log, "--out", tmp_path / "out", in_process=True)
    assert result.returncode == 0, result.stderr


def _scale_orientation(factor: float) -> object:
    def change(msg: object) -> None:
        q = msg.pose.pose.orientation  # type: ignore[attr-defined]
        q.x, q.y, q.z, q.w = (factor * v for v in (q.x, q.y, q.z, q.w))

    return change


@pytest.mark.parametrize(
    ("factor", "what"), [(0.9, "norm 0.9"), (1000.0, "norm 1000"), (0.0, "all zero")]
)
def test_a_non_unit_quaternion_is_refused_naming_topic_and_sample(
    tmp_path: Path, msgs: list, factor: float, what: str
) -> None:
    edit(msgs, "/odom", 7, _scale_orientation(factor))
    log = write_mcap(tmp_path / "q.mcap", msgs)
    assert_one_line_error(run_cli("info", log, in_process=True), "/odom", "sample 7", what)
    _replay(log, tmp_path, "/odom", "sample 7", what)


def test_a_quaternion_within_the_tolerance_is_normalised(tmp_path: Path, msgs: list) -> None:
    clean = read_recording(write_mcap(tmp_path / "a.mcap", msgs))
    edit(msgs, "/odom", 7, _scale_orientation(1.0004))
    near = read_recording(write_mcap(tmp_path / "b.mcap", msgs))
    assert clean.base is not None and near.base is not None
    np.testing.assert_allclose(near.base.theta_rad, clean.base.theta_rad, atol=1e-12)


def test_a_joint_named_twice_is_refused(tmp_path: Path, msgs: list) -> None:
    def twice(msg: object) -> None:
        msg.name = [*msg.name[:-1], msg.name[0]]  # type: ignore[attr-defined]

    edit(msgs, "/joint_states", 3, twice)
    log = write_mcap(tmp_path / "dup.mcap", msgs)
    assert_one_line_error(
        run_cli("info", log, in_process=True), "/joint_states", "arm_joint_1 twice"
    )
    _replay(log, tmp_path, "/joint_states", "arm_joint_1 twice")


def test_a_negative_stamp_is_refused(tmp_path: Path, msgs: list) -> None:
    def negative(msg: object) -> None:
        msg.header.stamp.sec = -5  # type: ignore[attr-defined]

    edit(msgs, "/spacenav/twist", 4, negative)
    log = write_mcap(tmp_path / "neg.mcap", msgs)
    _replay(log, tmp_path, "/spacenav/twist", "sample 4", "negative header stamp")


@pytest.mark.parametrize(
    ("topic", "change", "fragment"),
    [
        ("/joint_states", lambda m: m.position.__setitem__(2, 1e300), "position of arm_joint_3"),
        ("/spacenav/twist", lambda m: setattr(m.twist.linear, "x", 1e12), "linear.x = 1e+12"),
        ("/odom", lambda m: setattr(m.pose.pose.position, "x", 1e300), "pose.position.x"),
    ],
)
def test_absurd_values_are_refused(
    tmp_path: Path, msgs: list, topic: str, change, fragment: str
) -> None:
    edit(msgs, topic, 6, change)
    log = write_mcap(tmp_path / "big.mcap", msgs)
    _replay(log, tmp_path, topic, "sample 6", fragment, "at most")


def test_samples_lacking_a_joint_are_reported(tmp_path: Path, msgs: list) -> None:
    def drop_one(msg: object) -> None:
        keep = [i for i, n in enumerate(msg.name) if n != "arm_joint_4"]  # type: ignore[attr-defined]
        msg.name = [msg.name[i] for i in keep]  # type: ignore[attr-defined]
        msg.position = msg.position[keep]  # type: ignore[attr-defined]
        msg.velocity = msg.velocity[keep]  # type: ignore[attr-defined]

    total = sum(1 for m in msgs if m[1] == "/joint_states")
    for k in (2, 5, 9):
        edit(msgs, "/joint_states", k, drop_one)
    log = write_mcap(tmp_path / "gaps.mcap", msgs)
    line = f"/joint_states: 3 of {total} messages name only some arm joints"
    assert line in _info_ok(log)
    assert any(line in n for n in read_recording(log).notes)
    result = run_cli("replay", log, "--out", tmp_path / "out", in_process=True)
    assert result.returncode == 0 and line in result.stdout, result.stderr


def test_a_corrupt_db3_is_one_line(tmp_path: Path, msgs: list) -> None:
    bag = write_bag(tmp_path / "bag", msgs, StoragePlugin.SQLITE3)
    db3 = next(bag.glob("*.db3"))
    data = bytearray(db3.read_bytes())
    page = 4096
    for at in range(2 * page, len(data), page):  # every b-tree page header but the schema's
        data[at : at + 8] = b"\xff" * 8
    db3.write_bytes(bytes(data))
    for command in (("info", bag), ("replay", bag, "--out", tmp_path / "o")):
        assert_one_line_error(run_cli(*command, in_process=True), str(bag))


@pytest.mark.parametrize("count", ["~", "-5", "abc"])
def test_a_count_that_is_no_number_in_metadata_yaml(tmp_path: Path, msgs: list, count: str) -> None:
    bag = write_bag(tmp_path / "bag", msgs, StoragePlugin.MCAP)
    meta = bag / "metadata.yaml"
    meta.write_text(re.sub(r"message_count: \d+", f"message_count: {count}", meta.read_text()))
    result = run_cli("info", bag, in_process=True)
    if result.returncode == 0:  # described from the messages themselves
        assert f"{len(msgs)} messages" in result.stdout
    else:
        assert_one_line_error(result, str(bag))
