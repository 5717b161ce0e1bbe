"""Bad input through `coordtool info` and read_recording: exit 1, one `error:` line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import zstandard
from mcap.reader import make_reader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from coordtool.app.flags import OPTION_FLAGS
from coordtool.errors import BadConfigError, BadLogError, MissingTopicError
from coordtool.logs import BaseFrom, ReadOptions, TimeSource, describe_log, read_recording
from tests.support.cli import assert_one_line_error, run_cli
from tests.support.data import THIRD_PARTY

STORE = get_typestore(Stores.ROS2_HUMBLE)


def _stamp(t_s: float) -> object:
    Time = STORE.types["builtin_interfaces/msg/Time"]
    Header = STORE.types["std_msgs/msg/Header"]
    sec = int(t_s)
    return Header(stamp=Time(sec=sec, nanosec=round((t_s - sec) * 1e9)), frame_id="")


def write_bag(
    path: Path,
    joint_states: list[tuple[float, list[str], list[float]]] = (),  # type: ignore[assignment]
    twists: list[tuple[float, list[float]]] = (),  # type: ignore[assignment]
) -> Path:
    """A ROS 2 bag folder (mcap storage) written by rosbags' own writer."""
    JointState = STORE.types["sensor_msgs/msg/JointState"]
    TwistStamped = STORE.types["geometry_msgs/msg/TwistStamped"]
    Twist = STORE.types["geometry_msgs/msg/Twist"]
    Vector3 = STORE.types["geometry_msgs/msg/Vector3"]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        js = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=STORE)
        tw = writer.add_connection("/spacenav/twist", TwistStamped.__msgtype__, typestore=STORE)
        for k, (t, names, pos) in enumerate(joint_states):
            msg = JointState(
                header=_stamp(t),
                name=names,
                position=np.array(pos, float),
                velocity=np.array([], float),
                effort=np.array([], float),
            )
            writer.write(js, 1_000_000 + k, STORE.serialize_cdr(msg, JointState.__msgtype__))
        for k, (t, v) in enumerate(twists):
            msg = TwistStamped(
                header=_stamp(t),
                twist=Twist(
                    linear=Vector3(x=v[0], y=v[1], z=v[2]), angular=Vector3(x=v[3], y=v[4], z=v[5])
                ),
            )
            writer.write(tw, 1_000_000 + k, STORE.serialize_cdr(msg, TwistStamped.__msgtype__))
    return path


ARM = [f"arm_joint_{i}" for i in range(1, 8)]
TWISTS = [(1.0 + 0.1 * k, [0.1, 0, 0, 0, 0, 0]) for k in range(5)]
JOINTS = [(1.0 + 0.1 * k, ARM, [0.1 * k] * 7) for k in range(5)]


def test_good_bag_reads(tmp_path: Path) -> None:
    # The baseline the bad cases below differ from: it must read cleanly.
    rec = read_recording(write_bag(tmp_path / "good", JOINTS, TWISTS))
    assert rec.arm is not None and rec.arm.q.shape == (5, 7)
    assert rec.commands.twist.shape == (5, 6)
    assert run_cli("info", tmp_path / "good", in_process=True).returncode == 0


def test_truncated_file(tmp_path: Path, run_log: Path) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(run_log.read_bytes()[: run_log.stat().st_size // 2])
    assert_one_line_error(run_cli("info", cut), str(cut), "MCAP")


def test_truncated_ros1_bag(tmp_path: Path) -> None:
    cut = tmp_path / "cut.bag"
    cut.write_bytes((THIRD_PARTY / "fake_joint_state.bag").read_bytes()[:400_000])
    assert_one_line_error(run_cli("info", cut, in_process=True), str(cut), "ROS 1 bag")


@pytest.mark.parametrize("where", [0.25, 0.5, 0.75])
def test_corrupt_chunk(tmp_path: Path, run_log: Path, where: float) -> None:
    data = bytearray(run_log.read_bytes())
    at = int(len(data) * where)
    data[at : at + 64] = bytes(64)  # zero a stretch inside a compressed chunk
    bad = tmp_path / "corrupt.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(BadLogError, match=r"corrupt\.mcap"):
        read_recording(bad)
    assert_one_line_error(run_cli("info", bad, in_process=True), str(bad))


@pytest.mark.parametrize("where", [0.2, 0.4, 0.6, 0.8])
def test_a_flipped_bit_in_a_chunk_is_refused(tmp_path: Path, run_log: Path, where: float) -> None:
    """One bit of a chunk's compressed records changed: mcap's reader (as it reads by
    default) and ours refuse the file, by the chunk's zstd checksum; without it most such
    flips decompress to other numbers, unseen."""
    data = bytearray(run_log.read_bytes())
    with run_log.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    chunk = max(summary.chunk_indexes, key=lambda c: c.compressed_size)
    start = chunk.chunk_start_offset + chunk.chunk_length - chunk.compressed_size
    data[start + int(chunk.compressed_size * where)] ^= 0x04
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(data))
    with bad.open("rb") as f, pytest.raises(zstandard.ZstdError):
        for _ in make_reader(f).iter_messages():
            pass
    with pytest.raises(BadLogError, match=r"flipped\.mcap"):
        read_recording(bad)
    assert_one_line_error(run_cli("replay", bad, "--out", tmp_path / "out"), str(bad))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("suffix", [".mcap", ".bag"])
def test_random_bytes(tmp_path: Path, suffix: str) -> None:
    junk = tmp_path / f"junk{suffix}"
    junk.write_bytes(np.random.default_rng(1).bytes(4096))
    assert_one_line_error(
        run_cli("info", junk, in_process=True), str(junk), "expected an .mcap file"
    )


def test_empty_bag_is_described_and_replay_refuses_it(tmp_path: Path) -> None:
    empty = write_bag(tmp_path / "empty")
    info = run_cli("info", empty, in_process=True)
    assert info.returncode == 0, info.stderr
    assert "0 messages" in info.stdout and "/spacenav/twist" in info.stdout
    assert "missing for replay: messages: the log holds none" in info.stdout
    replay = run_cli("replay", empty, "--out", tmp_path / "out", in_process=True)
    assert_one_line_error(replay, str(empty), "no messages")
    assert not (tmp_path / "out").exists()


def test_directory_that_is_no_bag(tmp_path: Path) -> None:
    folder = tmp_path / "photos"
    folder.mkdir()
    (folder / "a.txt").write_text("hello")
    assert_one_line_error(run_cli("info", folder, in_process=True), str(folder), "metadata.yaml")


def test_no_such_path(tmp_path: Path) -> None:
    assert_one_line_error(
        run_cli("info", tmp_path / "nope.mcap", in_process=True), "nope.mcap", "no such file"
    )


def test_names_and_positions_of_different_lengths(tmp_path: Path) -> None:
    joints = [*JOINTS[:2], (1.2, ARM, [0.0] * 6), *JOINTS[3:]]
    bag = write_bag(tmp_path / "short", joints, TWISTS)
    with pytest.raises(BadLogError, match=r"/joint_states: message 2 has 7 names, 6 positions"):
        read_recording(bag)
    assert_one_line_error(
        run_cli("info", bag, in_process=True), str(bag), "/joint_states", "7 names, 6 positions"
    )


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_joint_position(tmp_path: Path, value: float) -> None:
    joints = [*JOINTS[:3], (1.3, ARM, [0.0, 0.0, value, 0, 0, 0, 0]), *JOINTS[4:]]
    bag = write_bag(tmp_path / "nan", joints, TWISTS)
    with pytest.raises(BadLogError, match=rf"sample 3 has position of arm_joint_3 = {value}"):
        read_recording(bag)
    assert_one_line_error(
        run_cli("info", bag, in_process=True), str(bag), f"arm_joint_3 = {value}", "finite"
    )


def test_non_finite_twist(tmp_path: Path) -> None:
    twists = [*TWISTS[:1], (1.1, [0, 0, 0, 0, 0, np.nan]), *TWISTS[2:]]
    bag = write_bag(tmp_path / "nan", JOINTS, twists)
    with pytest.raises(BadLogError, match=r"/spacenav/twist: sample 1 has angular\.z = nan"):
        read_recording(bag)
    assert_one_line_error(
        run_cli("info", bag, in_process=True), "/spacenav/twist", "angular.z = nan"
    )


def test_timestamps_going_backwards(tmp_path: Path) -> None:
    joints = [JOINTS[0], JOINTS[2], JOINTS[1], *JOINTS[3:]]
    bag = write_bag(tmp_path / "back", joints, TWISTS)
    with pytest.raises(BadLogError, match=r"/joint_states: time goes backwards at sample 2"):
        read_recording(bag)
    # The hint names the ReadOptions field, or the flag where the command line labels it.
    with pytest.raises(BadLogError, match=r"stamps \(try time_source log\)$"):
        read_recording(bag)
    with pytest.raises(BadLogError, match=r"stamps \(try --time log\)$"):
        read_recording(bag, ReadOptions(option_labels=OPTION_FLAGS))
    line = assert_one_line_error(
        run_cli("info", bag, in_process=True), str(bag), "/joint_states", "backwards"
    )
    assert line.endswith("(try --time log)")
    # Log times do increase: --time log (TimeSource.LOG) reads the same bag.
    assert read_recording(bag, ReadOptions(time_source=TimeSource.LOG)).arm is not None


def test_no_spaceball_topic(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "arm_only", JOINTS, [])
    # A log without commands cannot be replayed (read_recording refuses it) ...
    with pytest.raises(
        MissingTopicError, match=r"arm_only: /spacenav/twist: the spaceball topic holds no messages"
    ):
        read_recording(bag)
    with pytest.raises(MissingTopicError, match=r"fake_joint_state\.bag: no spaceball topic"):
        read_recording(THIRD_PARTY / "fake_joint_state.bag")
    # ... while info describes it and says what is missing, and a wrong flag is an error.
    result = run_cli("info", THIRD_PARTY / "fake_joint_state.bag", in_process=True)
    assert result.returncode == 0 and "missing for replay: commands" in result.stdout
    bad_flag = run_cli("info", bag, "--twist-topic", "/spacenav/joy", in_process=True)
    assert_one_line_error(bad_flag, "--twist-topic /spacenav/joy", "no such topic")


def test_ambiguous_topics_list_candidates_and_flag() -> None:
    with pytest.raises(
        MissingTopicError,
        match=r"/turtle1/cmd_vel, /turtle2/cmd_vel; choose one with twist_topic",
    ):
        read_recording(THIRD_PARTY / "example.bag")


def test_base_from_wheels_without_wheel_joints_names_the_choice(tmp_path: Path) -> None:
    """info's missing line names the ReadOptions field, or the flag where the CLI labels it."""
    bag = write_bag(tmp_path / "arm", JOINTS, TWISTS)
    options = ReadOptions(base_from=BaseFrom.WHEELS)
    assert "base pose: base_from wheels, but no wheel joints" in describe_log(bag, options).missing
    flagged = ReadOptions(base_from=BaseFrom.WHEELS, option_labels=OPTION_FLAGS)
    assert (
        "base pose: --base-from wheels, but no wheel joints" in describe_log(bag, flagged).missing
    )
    result = run_cli("info", bag, "--base-from", "wheels", in_process=True)
    assert "base pose: --base-from wheels, but no wheel joints" in result.stdout
    with pytest.raises(BadConfigError, match=r"option_labels: 'time'; expected one of time_sou"):
        ReadOptions(option_labels=(("time", "--time"),))
