"""write_trace_log: valid ROS 2 MCAPs that mcap, mcap_ros2, rosbags and we read."""

from __future__ import annotations

import dataclasses
import tracemalloc
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from coordtool.core.trace import ControllerTrace
from coordtool.errors import BadResultError
from coordtool.logs import BaseFrom, ReadOptions, read_recording
from coordtool.logs.mcap_writer import JoyMessage, write_trace_log
from tests.logs.logdata import CONTROLLERS, traces_from_frame

EXPECTED_TOPICS = {
    "/spacenav/twist": "geometry_msgs/msg/Twist",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/robot_description": "std_msgs/msg/String",
} | {
    f"/{c}/{leaf}": msgtype
    for c in CONTROLLERS
    for leaf, msgtype in (
        ("joint_states", "sensor_msgs/msg/JointState"),
        ("odom", "nav_msgs/msg/Odometry"),
        ("ee_pose", "geometry_msgs/msg/PoseStamped"),
        ("ee_pose_desired", "geometry_msgs/msg/PoseStamped"),
    )
}


def tf_messages(steps: int) -> int:
    """/tf messages of a 100 Hz run of that many steps at 20 Hz: steps 0, 5, 10 ... and the last."""
    return len(range(0, steps, 5)) + ((steps - 1) % 5 != 0)


def test_mcap_reader_validates_crcs_and_decodes_every_message(run_log: Path, run_data) -> None:
    timeseries, commands = run_data
    steps = len(timeseries) // len(CONTROLLERS)
    counts: dict[str, int] = {}
    with run_log.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {ch.topic: summary.schemas[ch.schema_id] for ch in summary.channels.values()}
        assert {t: s.name for t, s in schemas.items()} == EXPECTED_TOPICS
        assert all(s.encoding == "ros2msg" and s.data for s in schemas.values())
        for _, channel, _, decoded in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/robot_description":
                assert "<robot" in decoded.data
    assert counts["/robot_description"] == 1
    assert counts["/spacenav/twist"] == commands.t_s.size + 1  # + the zero at t_end_s
    assert steps == 200 and tf_messages(steps) == 41
    assert counts["/tf"] == tf_messages(steps) * len(CONTROLLERS)
    assert counts["/tf_static"] == 1
    for c in CONTROLLERS:
        assert counts[f"/{c}/joint_states"] == steps


def test_rosbags_reads_the_log(run_log: Path, robot, run_data) -> None:
    timeseries, _ = run_data
    with AnyReader([run_log]) as reader:
        assert {t: i.msgtype for t, i in reader.topics.items()} == EXPECTED_TOPICS
        topics = ("/traditional/joint_states", "/tf", "/tf_static")
        conns = [c for c in reader.connections if c.topic in topics]
        joints, frames = [], {"/tf": set(), "/tf_static": set()}
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/traditional/joint_states":
                joints.append(msg)
            else:
                frames[conn.topic] |= {
                    (t.header.frame_id, t.child_frame_id) for t in msg.transforms
                }
    assert joints[0].name == [*robot.joint_names, *robot.wheel_joint_names]
    trad = timeseries[timeseries["controller"] == "traditional"]
    q = np.array([m.position[:7] for m in joints])
    np.testing.assert_allclose(q, trad[[f"q_{i}" for i in range(1, 8)]].to_numpy())
    for c in CONTROLLERS:
        assert ("world", f"{c}/base_link") in frames["/tf"]
        assert (f"{c}/arm_link_6", f"{c}/arm_link_7") in frames["/tf"]
        assert (f"{c}/base_link", f"{c}/arm_base_link") in frames["/tf_static"]
        assert (f"{c}/arm_link_7", f"{c}/ee_link") in frames["/tf_static"]  # a fixed joint
    assert len(frames["/tf"]) == len(CONTROLLERS) * 8
    assert len(frames["/tf_static"]) == len(CONTROLLERS) * 2


def test_own_reader_round_trip(run_log: Path, robot, run_data) -> None:
    timeseries, commands = run_data
    rec = read_recording(run_log, ReadOptions.for_robot(robot))
    # The perceptive namespace is the usual choice in coordtool's own logs, and it says so.
    assert rec.arm is not None and rec.arm.topic == "/perceptive/joint_states"
    assert any("/perceptive/joint_states" in n and "/traditional" in n for n in rec.notes)
    perc = timeseries[timeseries["controller"] == "perceptive"]
    np.testing.assert_allclose(rec.arm.q, perc[[f"q_{i}" for i in range(1, 8)]].to_numpy())
    np.testing.assert_allclose(rec.arm.qd, perc[[f"u_{i}" for i in range(1, 8)]].to_numpy())
    assert rec.arm.t_s == pytest.approx(perc["t"].to_numpy())
    assert rec.wheels is not None
    np.testing.assert_allclose(rec.wheels.qd, perc[["u_l", "u_r"]].to_numpy())
    dt = np.diff(perc["t"].to_numpy())
    np.testing.assert_allclose(np.diff(rec.wheels.q[:, 0]), perc["u_l"].to_numpy()[:-1] * dt)
    assert rec.base is not None
    np.testing.assert_allclose(rec.base.x_m, perc["base_x"].to_numpy())
    np.testing.assert_allclose(rec.base.theta_rad, perc["base_theta"].to_numpy(), atol=1e-12)
    assert np.all(rec.base.v_mps[1:] > 0)
    np.testing.assert_allclose(rec.commands.t_s[:-1], commands.t_s, atol=1e-9)
    np.testing.assert_allclose(rec.commands.twist[:-1], commands.twist)
    assert not rec.commands.twist[-1].any()
    assert rec.ee_pose is not None
    k = 17
    T = robot.fk(perc[["base_x", "base_y", "base_theta"]].to_numpy()[k], rec.arm.q[k])
    np.testing.assert_allclose(rec.ee_pose.T[k], T, atol=1e-9)


def _transform(tf) -> np.ndarray:
    """The 4x4 of a geometry_msgs/TransformStamped."""
    r, p = tf.transform.rotation, tf.transform.translation
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(r.w, r.x, r.y, r.z).matrix()
    T[:3, 3] = p.x, p.y, p.z
    return T


def _in_world(tree: dict[str, tuple[str, np.ndarray]], frame: str) -> np.ndarray:
    """T_world_frame composed along the tree (child -> (parent, T_parent_child))."""
    T = np.eye(4)
    while frame != "world":
        parent, T_parent_frame = tree[frame]
        T, frame = T_parent_frame @ T, parent
    return T


def test_tf_static_and_tf_composed_are_pinocchios_forward_kinematics(run_log, robot) -> None:
    """Every frame at every published step of a controller: /tf_static and /tf composed,
    against pin.framesForwardKinematics of the logged joint states placed by the logged
    odometry, and /tf's steps against the rule counted from the joint states' times."""
    topics = ["/tf", "/tf_static", "/perceptive/joint_states", "/perceptive/odom"]
    got: dict[str, list[tuple[int, object]]] = {t: [] for t in topics}
    with run_log.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for _, channel, message, msg in reader.iter_decoded_messages(topics=topics):
            got[channel.topic].append((message.log_time, msg))
    ((_, static),) = got["/tf_static"]
    tree = {tf.child_frame_id: (tf.header.frame_id, _transform(tf)) for tf in static.transforms}
    tf = [(t, m) for t, m in got["/tf"] if m.transforms[0].child_frame_id == "perceptive/base_link"]
    joint_t = np.array([t for t, _ in got["/perceptive/joint_states"]]) / 1e9
    kept = [0]  # the rule, step by step: 20 Hz, from the first step, and the last
    for i in range(1, joint_t.size):
        if joint_t[i] - joint_t[kept[-1]] >= 1 / 20 - 1e-9:
            kept.append(i)
    kept += [] if kept[-1] == joint_t.size - 1 else [joint_t.size - 1]
    assert [t for t, _ in tf] == [got["/perceptive/joint_states"][i][0] for i in kept]
    odom = dict(got["/perceptive/odom"])
    data = robot.model.createData()
    frames = [f.name for f in robot.model.frames]
    for t, msg in tf:
        ((_, joints),) = [m for m in got["/perceptive/joint_states"] if m[0] == t]
        pin.framesForwardKinematics(
            robot.model, data, robot.joints.configuration(np.array(joints.position[:7]))
        )
        pose = odom[t].pose.pose
        T_world_base = np.eye(4)
        T_world_base[:3, :3] = pin.Quaternion(
            pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z
        ).matrix()
        T_world_base[:3, 3] = pose.position.x, pose.position.y, pose.position.z
        at_t = tree | {m.child_frame_id: (m.header.frame_id, _transform(m)) for m in msg.transforms}
        children = [c for c in at_t if c.startswith("perceptive/")]
        assert len(children) == 10
        for child in children:
            name = child.removeprefix("perceptive/")
            expected = T_world_base
            if name != "base_link":
                oMf = data.oMf[frames.index(name)].homogeneous
                expected = T_world_base @ robot.T_base_arm @ oMf
            np.testing.assert_allclose(_in_world(at_t, child), expected, atol=1e-12, err_msg=child)
        for m in msg.transforms:
            q = m.transform.rotation
            assert np.hypot.reduce([q.x, q.y, q.z, q.w]) == pytest.approx(1, abs=1e-15)
            assert (m.header.stamp.sec, m.header.stamp.nanosec) == divmod(t, 10**9)


def test_tf_static_holds_the_pairs_that_never_move_once(run_log, robot) -> None:
    """Its pairs are those whose T_parent_child is the same at two random postures."""
    rng = np.random.default_rng(4)
    a, b = (robot.arm_link_poses(robot.home + rng.uniform(-1, 1, 7)) for _ in range(2))
    fixed = [(p, c) for (p, c, Ta), (_, _, Tb) in zip(a, b, strict=True) if np.allclose(Ta, Tb)]
    assert fixed[0] == ("arm_root", "arm_base_link")  # as base_link -> arm_base_link
    fixed[0] = ("base_link", "arm_base_link")
    with run_log.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        messages = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/tf_static"])]
    assert len(messages) == 1
    pairs = [(t.header.frame_id, t.child_frame_id) for t in messages[0].transforms]
    assert pairs == [(f"{c}/{p}", f"{c}/{k}") for c in CONTROLLERS for p, k in fixed]
    np.testing.assert_allclose(_transform(messages[0].transforms[0]), robot.T_base_arm, atol=1e-15)


@pytest.mark.parametrize("rate_hz", [20.0, 100.0])
def test_own_reader_takes_the_base_from_tf_at_its_rate(tmp_path, robot, run_data, rate_hz) -> None:
    """--base-from tf on a controller's frame: the base at /tf's steps (every 5th and the
    last at 20 Hz; every step at 100, as logs without /tf_static have it)."""
    timeseries, commands = run_data
    traces = traces_from_frame(timeseries, robot.n_joints)
    path = write_trace_log(tmp_path / "log.mcap", robot, traces, commands, tf_rate_hz=rate_hz)
    options = ReadOptions.for_robot(robot, base_from=BaseFrom.TF, base_frame="perceptive/base_link")
    rec = read_recording(path, options)
    assert rec.base is not None and rec.base.topic == "/tf" and rec.base.frame_id == "world"
    perc = timeseries[timeseries["controller"] == "perceptive"]
    steps = len(perc)
    kept = sorted({*range(0, steps, round(100 / rate_hz)), steps - 1})
    np.testing.assert_allclose(rec.base.t_s, perc["t"].to_numpy()[kept], atol=1e-9)
    np.testing.assert_allclose(rec.base.x_m, perc["base_x"].to_numpy()[kept], atol=1e-15)
    np.testing.assert_allclose(rec.base.theta_rad, perc["base_theta"].to_numpy()[kept], atol=1e-12)


def test_other_controller_by_override(run_log: Path) -> None:
    rec = read_recording(
        run_log,
        ReadOptions(joints_topic="/traditional/joint_states", odom_topic="/traditional/odom"),
    )
    assert rec.arm is not None and rec.arm.topic == "/traditional/joint_states"
    assert rec.base is not None and rec.base.child_frame_id == "traditional/base_link"


def test_failure_at_the_rename_leaves_nothing_behind(tmp_path: Path, robot, run_data) -> None:
    timeseries, commands = run_data
    target = tmp_path / "log.mcap"
    target.mkdir()  # the whole file is written, then cannot replace a folder
    with pytest.raises(OSError):
        write_trace_log(target, robot, traces_from_frame(timeseries, robot.n_joints), commands)
    assert [p.name for p in tmp_path.iterdir()] == ["log.mcap"]
    assert target.is_dir() and not any(target.iterdir())


def _messages(path: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, data) of every message in file order, CRCs checked."""
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        return [
            (ch.topic, m.log_time, bytes(m.data))
            for _, ch, m in reader.iter_messages(log_time_order=False)
        ]


@pytest.fixture(scope="module")
def uneven_traces(robot, run_data) -> tuple[ControllerTrace, ...]:
    """The run's traces, the perceptive one shorter and without a reference for 10 steps."""
    trad, perc = traces_from_frame(run_data[0], robot.n_joints)
    pose_ref = perc.pose_ref.copy()
    pose_ref[:10] = np.nan
    rows = slice(0, perc.steps - 23)
    fields = {f: getattr(perc, f)[rows] for f in ("t_s", "pose", "u", "base", "q")}
    return trad, dataclasses.replace(perc, pose_ref=pose_ref[rows], **fields)


def test_joy_and_metadata_are_added_and_nothing_else_changes(
    tmp_path: Path, robot, run_log, run_data
) -> None:
    traces = traces_from_frame(run_data[0], robot.n_joints)
    joy = [
        JoyMessage(50_000_000, [0.5, -0.25, 0.0, 0.0, 0.0, 1.0], [0]),
        JoyMessage(120_000_000, [0.0] * 6, [1, 0]),  # a second button seen: a longer record
        JoyMessage(120_000_000, [0.125] * 6, [1, 1]),
        JoyMessage(3_000_000_000, [-1.0] * 6, []),
    ]
    meta = {"coordtool.record": {"rate_hz": "100.0", "seed": "3"}}
    path = write_trace_log(
        tmp_path / "log.mcap", robot, traces, run_data[1], joy=joy, metadata=meta, window_steps=7
    )
    messages = _messages(path)
    assert [m for m in messages if m[0] != "/spacenav/joy"] == _messages(run_log)
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        decoded = [
            (message.log_time, msg)
            for _, channel, message, msg in reader.iter_decoded_messages(log_time_order=False)
            if channel.topic == "/spacenav/joy"
        ]
        assert {m.name: dict(m.metadata) for m in reader.iter_metadata()} == meta
        summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.metadata_count == 1 and len(summary.metadata_indexes) == 1
    assert [t for t, _ in decoded] == [j.t_ns for j in joy]
    for (_, msg), j in zip(decoded, joy, strict=True):
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(j.t_ns, 10**9)
        assert list(msg.axes) == pytest.approx(j.axes) and list(msg.buttons) == j.buttons


def test_chunks_do_not_change_the_messages(tmp_path: Path, robot, run_data, uneven_traces) -> None:
    commands = run_data[1]
    small = write_trace_log(tmp_path / "a.mcap", robot, uneven_traces, commands, window_steps=7)
    whole = write_trace_log(tmp_path / "b.mcap", robot, uneven_traces, commands, window_steps=10**6)
    messages = _messages(small)
    assert messages == _messages(whole)
    assert [t for _, t, _ in messages] == sorted(t for _, t, _ in messages)
    with small.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.chunk_count > 200 / 7
    topics = [topic for topic, _, _ in messages]
    perc = uneven_traces[1]
    assert topics.count("/perceptive/ee_pose_desired") == perc.steps - 10
    assert topics.count("/perceptive/joint_states") == perc.steps
    assert topics.count("/tf") == tf_messages(uneven_traces[0].steps) + tf_messages(perc.steps)
    assert topics.count("/tf_static") == 1 and topics.index("/tf_static") == 1


def test_rosbags_reads_a_log_of_many_chunks(tmp_path: Path, robot, run_data, uneven_traces) -> None:
    path = write_trace_log(tmp_path / "log.mcap", robot, uneven_traces, run_data[1], window_steps=5)
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == "/perceptive/joint_states"]
        stamps = [
            reader.deserialize(raw, conn.msgtype).header.stamp.nanosec
            for conn, _, raw in reader.messages(connections=conns)
        ]
    expected = np.round(uneven_traces[1].t_s * 1e9).astype(np.int64) % 1_000_000_000
    assert stamps == expected.tolist()


def test_decreasing_times_leave_nothing_behind(tmp_path: Path, robot, run_data) -> None:
    trad, perc = traces_from_frame(run_data[0], robot.n_joints)
    t = perc.t_s.copy()
    t[50] = t[10]
    backwards = dataclasses.replace(perc, t_s=t)
    with pytest.raises(BadResultError, match="perceptive: step times decrease"):
        write_trace_log(tmp_path / "log.mcap", robot, (trad, backwards), run_data[1])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_memory_is_bounded_by_a_chunk_not_the_run(tmp_path: Path, robot, run_data) -> None:
    """Writing 120 000 steps (31 MB of trace arrays) allocates a few chunks' worth (~10 MB),
    no more than writing half of them."""
    trad, _ = traces_from_frame(run_data[0], robot.n_joints)
    fields = ("pose", "pose_ref", "u", "base", "q")
    peaks, trace_bytes = [], 0
    for steps in (60_000, 120_000):
        reps = steps // trad.steps
        long = dataclasses.replace(
            trad,
            t_s=np.arange(reps * trad.steps) / 100.0,
            **{f: np.tile(getattr(trad, f), (reps, 1)) for f in fields},
        )
        trace_bytes = sum(getattr(long, f).nbytes for f in ("t_s", *fields))
        tracemalloc.start()
        try:
            write_trace_log(tmp_path / "log.mcap", robot, (long,), run_data[1])
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
    assert trace_bytes > 30e6
    assert peaks[1] < trace_bytes / 2  # a copy of the run would be more than all of it
    assert peaks[1] < 1.1 * peaks[0]  # twice the steps, the same chunks


def test_a_log_of_no_controller_has_an_empty_tf_static(tmp_path: Path, robot, run_data) -> None:
    path = write_trace_log(tmp_path / "log.mcap", robot, (), run_data[1])
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        static = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/tf_static", "/tf"])]
    assert len(static) == 1 and list(static[0].transforms) == []
