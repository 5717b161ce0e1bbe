"""open_recording: the Recording of read_recording, bit for bit, its rows read back from files."""

from __future__ import annotations

import dataclasses
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from coordtool.core.kinematics import MobileManipulator
from coordtool.errors import BadLogError, CoordtoolError
from coordtool.logs import (
    ReadOptions,
    TimeSource,
    read_recording,
    row_checks,
    row_files,
    stream_times,
)
from coordtool.logs.buffers import RowBuffer
from coordtool.logs.row_checks import _unwrap
from coordtool.logs.row_files import RowWriter, SpillBuffer
from coordtool.logs.streamed import open_recording
from tests.reliability.logfiles import edit, session_messages, write_mcap
from tests.support.robotlogs import Session, simulate_session

SAMPLE_LOGS = Path(__file__).parents[2] / "sample_logs"
SAMPLES = ("spaceball.mcap", "spaceball.bag", "spaceball_ros2")


def _same(a: object, b: object, where: str = "") -> None:
    if dataclasses.is_dataclass(a):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    else:
        assert a == b, where


@pytest.fixture
def small_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Blocks of 7 rows: every series spans many, the last one partly filled."""
    monkeypatch.setattr(row_files, "FILE_BLOCK_ROWS", 7)


@pytest.mark.parametrize("name", SAMPLES)
def test_load_is_read_recording_bit_for_bit(name: str, small_blocks: None) -> None:
    log = SAMPLE_LOGS / name
    with open_recording(log) as streamed:
        assert streamed.arm is not None and streamed.base is not None
        loaded = streamed.load()
        half = streamed.arm.t_s.size // 2
        block = streamed.arm.block(half - 5, half + 9)
    whole = read_recording(log)
    _same(whole, loaded)
    assert whole.arm is not None
    np.testing.assert_array_equal(block.q, whole.arm.q[half - 5 : half + 9])


def test_the_rows_folder_is_beside_the_path_given_and_removed_when_the_block_ends(
    tmp_path: Path,
) -> None:
    with open_recording(SAMPLE_LOGS / "spaceball.mcap", beside=tmp_path / "out"):
        (folder,) = tmp_path.iterdir()
        assert folder.name.startswith(f".out.{os.getpid()}.") and folder.name.endswith(".tmp")
        assert (folder / "arm.final").is_file()
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def session(robot: MobileManipulator) -> Session:
    return simulate_session(robot, duration_s=3.0, block=None)


def _orientation(factor: float):
    def change(msg: object) -> None:
        q = msg.pose.pose.orientation  # type: ignore[attr-defined]
        q.x, q.y, q.z, q.w = (factor * v for v in (q.x, q.y, q.z, q.w))

    return change


def _set(field: str, value: float):
    def change(msg: object) -> None:
        obj = msg
        *path, leaf = field.split(".")
        for part in path:
            obj = getattr(obj, part)
        setattr(obj, leaf, value)

    return change


def _position(j: int, value: float):
    return lambda msg: msg.position.__setitem__(j, value)


# Several bad samples in different blocks: the error read_recording gives names the first
# of the kind it reports first (a quaternion, else a NaN or infinity, else a bound).
EDITS = {
    "bound then NaN": [
        ("/joint_states", 6, _position(2, 1e300)),
        ("/joint_states", 40, _position(1, np.nan)),
    ],
    "two bounds": [
        ("/joint_states", 30, _position(2, 1e300)),
        ("/joint_states", 9, _position(4, -1e9)),
    ],
    "NaN then quaternion": [
        ("/odom", 3, _set("pose.pose.position.x", np.inf)),
        ("/odom", 50, _orientation(0.5)),
    ],
    "odom bound": [("/odom", 20, _set("pose.pose.position.y", 1e300))],
    "twist bound": [("/spacenav/twist", 12, _set("twist.linear.x", 1e12))],
}


@pytest.mark.parametrize("case", sorted(EDITS))
def test_errors_are_read_recordings(
    tmp_path: Path, session: Session, robot: MobileManipulator, small_blocks: None, case: str
) -> None:
    msgs = session_messages(session, robot)
    for topic, index, change in EDITS[case]:
        edit(msgs, topic, index, change)
    log = write_mcap(tmp_path / "bad.mcap", msgs)
    with pytest.raises(BadLogError) as whole:
        read_recording(log)
    with pytest.raises(BadLogError) as streamed, open_recording(log):
        pass
    assert str(streamed.value) == str(whole.value)


def test_a_bad_optional_pose_is_a_note_as_in_read_recording(small_blocks: None) -> None:
    log = SAMPLE_LOGS / "spaceball.mcap"
    with open_recording(log) as streamed:
        notes = streamed.notes
    assert notes == read_recording(log).notes


@pytest.mark.parametrize("sizes", [(1, 5, 3, 40), (64,), (2, 2, 2, 2, 2, 2, 2, 50)])
def test_unwrap_block_by_block_is_numpys(sizes: tuple[int, ...]) -> None:
    rng = np.random.default_rng(len(sizes))
    theta = np.cumsum(rng.normal(0.0, 2.0, sum(sizes)))
    theta = np.mod(theta + np.pi, 2 * np.pi) - np.pi  # wrapped, with jumps across +-pi
    theta[10] = theta[9] + np.pi  # a difference of exactly pi
    theta[0] = -0.0  # np.unwrap leaves it -0.0
    state: dict[str, float] = {}
    parts, a = [], 0
    for k in sizes:
        parts.append(_unwrap(theta[a : a + k].copy(), state))
        a += k
    assert np.concatenate(parts).tobytes() == np.unwrap(theta).tobytes()


def test_take_reads_rows_across_blocks(tmp_path: Path, small_blocks: None) -> None:
    rows = np.arange(60.0).reshape(20, 3)
    writer = RowWriter(tmp_path / "r.rows", 3)
    writer.write(rows[:11])
    writer.write(rows[11:])
    file = writer.finish()
    index = np.array([0, 0, 6, 7, 13, 19, 19])
    np.testing.assert_array_equal(file.take(index), rows[index])
    np.testing.assert_array_equal(file.read(5, 9), rows[5:9])
    np.testing.assert_array_equal(file.read(18, 30), rows[18:])


def _stamp(sec: int, nanosec: int = 0):
    def change(msg: object) -> None:
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec  # type: ignore[attr-defined]

    return change


# Stamps a block apart: zeros dropped or kept (a clock starting at 0), a negative one,
# time going backwards, a topic with zero stamps only beside stamped ones (clocks aligned).
TIME_EDITS = {
    "zeros among stamps": [
        ("/joint_states", 5, _stamp(0)),
        ("/joint_states", 20, _stamp(0)),
        ("/odom", 33, _stamp(0)),
    ],
    "negative stamp": [("/joint_states", 12, _stamp(-5))],
    "backwards": [("/odom", 30, _stamp(0, 1000))],
    "twists unstamped": [("/spacenav/twist", None, _stamp(0))],  # None: every message
}


@pytest.mark.parametrize("case", sorted(TIME_EDITS))
@pytest.mark.parametrize("source", [TimeSource.HEADER, TimeSource.LOG])
def test_time_rules_are_read_recordings(
    tmp_path: Path,
    session: Session,
    robot: MobileManipulator,
    small_blocks: None,
    case: str,
    source: TimeSource,
) -> None:
    msgs = session_messages(session, robot)
    for topic, index, change in TIME_EDITS[case]:
        for i in [index] if index is not None else range(sum(m[1] == topic for m in msgs)):
            edit(msgs, topic, i, change)
    log = write_mcap(tmp_path / "times.mcap", msgs)
    options = ReadOptions(time_source=source)
    try:
        whole = read_recording(log, options)
    except BadLogError as err:
        with pytest.raises(BadLogError) as streamed, open_recording(log, options):
            pass
        assert str(streamed.value) == str(err)
        return
    with open_recording(log, options) as rec:
        _same(whole, rec.load())


@pytest.mark.parametrize("source", [TimeSource.HEADER, TimeSource.LOG])
def test_a_buffers_stamps_are_summed_up_once_and_only_under_header_stamps(
    monkeypatch: pytest.MonkeyPatch, small_blocks: None, source: TimeSource
) -> None:
    read = stream_times.stamp_stats
    counts: Counter[RowBuffer] = Counter()

    def counted(buf: row_files.SpillBuffer) -> stream_times.StampStats:
        counts[buf] += 1
        return read(buf)

    monkeypatch.setattr(stream_times, "stamp_stats", counted)
    monkeypatch.setattr(row_checks, "stamp_stats", counted)
    with open_recording(SAMPLE_LOGS / "spaceball.mcap", ReadOptions(time_source=source)) as rec:
        assert rec.arm is not None and rec.base is not None
    if source is TimeSource.LOG:
        assert counts == {}  # log times need no stamps
    else:  # the joints' messages, arm, wheels, base, commands: each read once
        assert len(counts) >= 5 and set(counts.values()) == {1}


def test_an_unwritable_rows_folder_is_one_line(tmp_path: Path) -> None:
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("")
    log = SAMPLE_LOGS / "spaceball.mcap"
    with (
        pytest.raises(CoordtoolError, match="cannot write the log's rows") as err,
        open_recording(log, beside=not_a_folder / "out"),
    ):
        pass
    assert "\n" not in str(err.value) and str(not_a_folder) in str(err.value)


def test_a_full_disk_while_spilling_is_one_line_not_a_damaged_log(
    tmp_path: Path, small_blocks: None
) -> None:
    full = Path("/dev/full")
    buf = SpillBuffer(tmp_path / "a.rows", 3)
    with full.open("wb", buffering=0) as rows, full.open("wb", buffering=0) as times:
        buf._files = (rows, times)
        with pytest.raises(CoordtoolError, match="No space left") as err:
            for k in range(20_000):
                buf.next_row(k, k)
    assert not isinstance(err.value, BadLogError)
    writer = RowWriter(tmp_path / "b.rows", 3)
    with full.open("wb", buffering=0) as f:
        writer._f = f
        with pytest.raises(CoordtoolError, match="No space left"):
            writer.write(np.zeros((4000, 3)))
