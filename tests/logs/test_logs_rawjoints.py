"""The raw JointState parsers agree with rosbags' deserializers, message by message."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from coordtool.bench.logs import make_joint_state_log, measure_joint_state_read_rate
from coordtool.errors import BadLogError
from coordtool.logs import TimeSource, read_joint_states
from coordtool.logs.decoders import JointSink
from coordtool.logs.rawjoints import decode_names, parse_cdr, parse_ros1
from coordtool.logs.timing import decide_time
from tests.support.data import THIRD_PARTY

STORE = get_typestore(Stores.ROS2_HUMBLE)
JointState = STORE.types["sensor_msgs/msg/JointState"]
Header = STORE.types["std_msgs/msg/Header"]
Time = STORE.types["builtin_interfaces/msg/Time"]


def joint_state(frame: str, names: list[str], pos: list[float], vel: list[float]) -> object:
    return JointState(
        header=Header(stamp=Time(sec=12, nanosec=345), frame_id=frame),
        name=names,
        position=np.array(pos, float),
        velocity=np.array(vel, float),
        effort=np.array([1.0] * len(vel), float),
    )


def assert_same(parsed, msg, cdr: bool) -> None:
    t_ns, key, n, pos, vel = parsed
    assert t_ns == msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    assert n == len(msg.name)
    assert decode_names(key, cdr) == tuple(msg.name)
    np.testing.assert_array_equal(pos, msg.position)
    np.testing.assert_array_equal(vel, msg.velocity)


def test_ros1_parser_on_every_message_of_a_real_bag() -> None:
    path = THIRD_PARTY / "fake_joint_state.bag"
    known = b""
    with AnyReader([path]) as reader:
        for conn, _, raw in reader.messages():
            parsed = parse_ros1(raw, known)
            assert_same(parsed, reader.deserialize(raw, conn.msgtype), cdr=False)
            known = parsed[1]


# Frame ids of every length mod 4 and 8, names of odd lengths, empty sequences: every
# alignment case of CDR.
CASES = [
    (frame, names, pos, vel)
    for frame in ("", "a", "ab", "abc", "base_link")
    for names, pos, vel in (
        ([], [], []),
        (["j"], [0.5], []),
        (["j", "joint_two"], [0.5, -1.0], [0.1, 0.2]),
        (["arm_joint_1", "xyz", "q"], [1.0, 2.0, 3.0], []),
    )
]


def test_cdr_parser_on_every_alignment_case() -> None:
    known = b""
    for frame, names, pos, vel in CASES:
        msg = joint_state(frame, names, pos, vel)
        raw = bytes(STORE.serialize_cdr(msg, JointState.__msgtype__))
        assert_same(parse_cdr(raw), msg, cdr=True)
        parsed = parse_cdr(raw, known)  # the shortcut must notice changed names
        assert parsed is not None
        assert_same(parsed, msg, cdr=True)
        known = parsed[1]


def test_big_endian_cdr_falls_back_to_rosbags(tmp_path: Path) -> None:
    msg = joint_state("f", ["b", "a"], [2.0, 1.0], [0.2, 0.1])
    raw = bytes(STORE.serialize_cdr(msg, JointState.__msgtype__, little_endian=False))
    assert parse_cdr(raw) is None
    sink = JointSink(
        tmp_path,
        "/joint_states",
        arm_names=("a", "b"),
        wheel_names=(),
        capacity=4,
        deserialize=lambda r: STORE.deserialize_cdr(r, JointState.__msgtype__),
    )
    sink.push_raw(raw, 0)
    arrays = sink.arrays(
        "arm", decide_time("/joint_states", sink.stamps(), True, TimeSource.HEADER)
    )
    assert arrays is not None
    np.testing.assert_array_equal(arrays[2], [[1.0, 2.0]])
    np.testing.assert_array_equal(arrays[3], [[0.1, 0.2]])


def test_truncated_message_is_a_bad_log(tmp_path: Path) -> None:
    msg = joint_state("f", ["a", "b"], [1.0, 2.0], [])
    raw = bytes(STORE.serialize_cdr(msg, JointState.__msgtype__))
    with pytest.raises((ValueError, struct.error)):  # both become BadLogError in feed()
        parse_cdr(raw[: len(raw) - 5])


def test_names_in_any_order_with_extra_joints(tmp_path: Path) -> None:
    path = THIRD_PARTY / "fake_joint_state.bag"
    series = read_joint_states(path, ("joint_5", "joint_2"))
    with AnyReader([path]) as reader:
        first = next(reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages())
    assert series.names == ("joint_5", "joint_2")
    np.testing.assert_array_equal(series.q[0], first.position[[5, 2]])
    assert series.q.shape == (2725, 2) and np.all(np.diff(series.t_s) >= 0)
    with pytest.raises(BadLogError, match="no message names all of joint_9"):
        read_joint_states(path, ("joint_9",))


def test_benchmark_runs_side_by_side(tmp_path: Path) -> None:
    log = make_joint_state_log(tmp_path / "joints.mcap", messages=500)
    rates = measure_joint_state_read_rate(log, rounds=1)
    assert rates.topic == "/joint_states" and rates.messages == 500
    assert rates.coordtool_msgs_per_s > 0 and rates.rosbags_msgs_per_s > 0
    series = read_joint_states(log, ("right_wheel_joint", "arm_joint_1"))
    assert series.q.shape == (500, 2) and np.isfinite(series.qd).all()
