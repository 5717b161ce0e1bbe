"""read_recording on ROS 1 bags and ROS 2 bag folders written here by rosbags' own writers."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from coordtool.errors import BadConfigError, BadLogError, MissingTopicError
from coordtool.logs import BaseFrom, JoyScale, LogFormat, ReadOptions, TimeSource, read_recording
from coordtool.logs.streamed import open_recording
from tests.support.cli import assert_one_line_error, run_cli
from tests.support.data import THIRD_PARTY

ARM = [f"arm_joint_{i}" for i in range(1, 8)]
WHEELS = ["left_wheel_joint", "right_wheel_joint"]
N = 20


def ros1_store():
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(
        get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf/msg/tfMessage")
    )
    return store


def _header(store, t_s: float, frame: str = ""):
    T = store.types
    sec = int(t_s)
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t_s - sec) * 1e9))
    if "seq" in store.fielddefs["std_msgs/msg/Header"][1][0]:
        return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def _quat(store, yaw: float):
    return store.types["geometry_msgs/msg/Quaternion"](
        x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2)
    )


def _vec(store, x: float, y: float, z: float):
    return store.types["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def _joint_state(store, t_s: float, names: list[str], q: list[float]):
    arr = np.array(q, float)
    return store.types["sensor_msgs/msg/JointState"](
        header=_header(store, t_s),
        name=names,
        position=arr,
        velocity=arr * 2,
        effort=np.array([], float),
    )


def yaw_at(k: int) -> float:
    return 2.5 + 0.1 * k  # crosses +pi, so theta must come out unwrapped


@pytest.fixture(scope="module")
def ros1_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Joy commands, arm and wheels in separate shuffled messages, base pose only in /tf."""
    store = ros1_store()
    T = store.types
    path = tmp_path_factory.mktemp("ros1") / "robot.bag"
    with Writer1(path) as w:
        joy = w.add_connection("/spacenav/joy", "sensor_msgs/msg/Joy", typestore=store)
        js = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        tf = w.add_connection("/tf", "tf/msg/tfMessage", typestore=store)
        for k in range(N):
            t = 100.0 + 0.01 * k
            log_ns = round(t * 1e9) + 1000
            axes = np.array([0.5, -0.5, 0.0, 0.0, 0.0, 1.0, 9.0], np.float32)
            msg = T["sensor_msgs/msg/Joy"](
                header=_header(store, t), axes=axes, buttons=np.array([0, 1], np.int32)
            )
            w.write(joy, log_ns, store.serialize_ros1(msg, joy.msgtype))
            arm = _joint_state(
                store, t, ["gripper", *ARM[::-1]], [9.0, *[0.01 * k + i for i in range(7)][::-1]]
            )
            w.write(js, log_ns, store.serialize_ros1(arm, js.msgtype))
            wheels = _joint_state(store, t, WHEELS, [0.1 * k, 0.2 * k])
            w.write(js, log_ns + 1, store.serialize_ros1(wheels, js.msgtype))
            transforms = [
                T["geometry_msgs/msg/TransformStamped"](
                    header=_header(store, t, parent),
                    child_frame_id=child,
                    transform=T["geometry_msgs/msg/Transform"](
                        translation=_vec(store, 0.1 * k, 1.0, 0.0), rotation=_quat(store, yaw_at(k))
                    ),
                )
                for parent, child in (("/odom", "/base_link"), ("base_link", "laser"))
            ]
            w.write(
                tf,
                log_ns + 2,
                store.serialize_ros1(T["tf/msg/tfMessage"](transforms=transforms), tf.msgtype),
            )
    return path


def test_ros1_bag_with_joy_split_joints_and_tf(ros1_bag: Path) -> None:
    rec = read_recording(
        ros1_bag, ReadOptions(joy_scale=JoyScale(linear_mps=0.2, angular_rad_s=0.4))
    )
    assert rec.format is LogFormat.ROS1_BAG
    np.testing.assert_allclose(rec.commands.twist[0], [0.1, -0.1, 0, 0, 0, 0.4], rtol=1e-6)
    assert rec.commands.twist.shape == (N, 6)
    assert rec.arm is not None and rec.arm.names == tuple(ARM)
    np.testing.assert_allclose(rec.arm.q[3], [0.03 + i for i in range(7)])
    np.testing.assert_allclose(rec.arm.qd[3], 2 * rec.arm.q[3])
    assert rec.wheels is not None
    np.testing.assert_allclose(rec.wheels.q[:, 1], 0.2 * np.arange(N))
    assert rec.base is not None
    assert (rec.base.frame_id, rec.base.child_frame_id) == ("odom", "base_link")
    np.testing.assert_allclose(rec.base.theta_rad, [yaw_at(k) for k in range(N)], atol=1e-9)
    assert np.isnan(rec.base.v_mps).all()
    # Header stamps are the times; log times are 1 us later.
    assert rec.t0_ns == 100_000_000_000
    np.testing.assert_allclose(rec.commands.t_s, 0.01 * np.arange(N), atol=1e-9)
    late = read_recording(ros1_bag, ReadOptions(time_source=TimeSource.LOG))
    assert late.t0_ns == 100_000_001_000


def test_a_named_base_frame_the_log_lacks_is_one_line_with_the_frames_seen(
    ros1_bag: Path, tmp_path: Path
) -> None:
    """Named (base_frame, the CLI's --base-frame), a frame /tf never reaches is an error in
    both readers, naming it, the topic and the frames there; the default base_link's
    absence leaves the base to the next source (a note, as before)."""
    line = (
        f"{ros1_bag}: base_frame base_footprint: /tf has no transform to it (nor to a frame "
        "above it on /tf_static); expected one of its child frames: base_link, laser"
    )
    options = ReadOptions(base_frame="base_footprint")
    with pytest.raises(MissingTopicError, match=f"^{re.escape(line)}$"):
        read_recording(ros1_bag, options)
    with (
        pytest.raises(MissingTopicError, match=f"^{re.escape(line)}$"),
        open_recording(ros1_bag, options, beside=tmp_path / "out"),
    ):
        pass
    assert list(tmp_path.iterdir()) == []  # no rows folder left
    with pytest.raises(BadConfigError, match=r"^--base-frame '/': expected a frame name"):
        ReadOptions(base_frame="/", option_labels=(("base_frame", "--base-frame"),))


@pytest.mark.parametrize("frame", ["turtle1", "turtle2"])
def test_a_third_party_tf_gives_the_poses_of_the_base_frame_named(frame: str) -> None:
    """turtlesim's /tf (example.bag): the named frame's transforms in world, as rosbags'
    own reader decodes them (x, y, yaw from the quaternion, the stamps' steps)."""
    bag = THIRD_PARTY / "example.bag"
    rows = []
    with AnyReader([bag]) as reader:
        tf = [c for c in reader.connections if c.topic == "/tf"]
        for conn, _, raw in reader.messages(connections=tf):
            for t in reader.deserialize(raw, conn.msgtype).transforms:
                if t.child_frame_id == frame:
                    q, p, s = t.transform.rotation, t.transform.translation, t.header.stamp
                    yaw = np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
                    rows.append((p.x, p.y, yaw, s.sec + s.nanosec * 1e-9))
    want = np.array(rows)
    options = ReadOptions(twist_topic="/turtle1/cmd_vel", base_frame=frame)
    base = read_recording(bag, options).base
    assert base is not None and (base.frame_id, base.child_frame_id) == ("world", frame)
    assert base.t_s.size == len(rows) > 1000
    np.testing.assert_array_equal(base.x_m, want[:, 0])
    np.testing.assert_array_equal(base.y_m, want[:, 1])
    np.testing.assert_allclose(base.theta_rad, np.unwrap(want[:, 2]), atol=1e-12)
    np.testing.assert_allclose(base.t_s - base.t_s[0], want[:, 3] - want[0, 3], atol=1e-9)


def write_ros2(path: Path, plugin: StoragePlugin, odom_x: float = 0.0) -> Path:
    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    with Writer2(path, version=8, storage_plugin=plugin) as w:
        conns = {
            name: w.add_connection(name, msgtype, typestore=store)
            for name, msgtype in (
                ("/spacenav/twist", "geometry_msgs/msg/TwistStamped"),
                ("/robot/joint_states", "sensor_msgs/msg/JointState"),
                ("/odom", "nav_msgs/msg/Odometry"),
                ("/ee_pose", "geometry_msgs/msg/PoseStamped"),
            )
        }
        cov = np.zeros(36)
        for k in range(N):
            t = 5.0 + 0.02 * k
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=odom_x + k, y=2.0, z=0.5),
                orientation=_quat(store, 0.3),
            )
            twist = T["geometry_msgs/msg/Twist"](
                linear=_vec(store, 0.3, 0, 0), angular=_vec(store, 0, 0, 0.1)
            )
            msgs = {
                "/spacenav/twist": T["geometry_msgs/msg/TwistStamped"](
                    header=_header(store, t, "tool"), twist=twist
                ),
                "/robot/joint_states": _joint_state(store, t, ARM + WHEELS, [0.1] * 9),
                "/odom": T["nav_msgs/msg/Odometry"](
                    header=_header(store, t, "odom"),
                    child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=cov),
                ),
                "/ee_pose": T["geometry_msgs/msg/PoseStamped"](
                    header=_header(store, t, "world"), pose=pose
                ),
            }
            for name, msg in msgs.items():
                conn = conns[name]
                w.write(conn, round(t * 1e9), store.serialize_cdr(msg, conn.msgtype))
    return path


@pytest.mark.parametrize("plugin", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_ros2_bag_folder(tmp_path: Path, plugin: StoragePlugin) -> None:
    rec = read_recording(write_ros2(tmp_path / "bag", plugin))
    assert rec.format is LogFormat.ROS2_BAG
    assert rec.commands.frame_id == "tool"
    np.testing.assert_allclose(rec.commands.twist[-1], [0.3, 0, 0, 0, 0, 0.1])
    assert rec.arm is not None and rec.arm.topic == "/robot/joint_states"
    assert rec.wheels is not None and rec.wheels.q.shape == (N, 2)
    assert rec.base is not None and rec.base.frame_id == "odom"
    np.testing.assert_allclose(rec.base.x_m, np.arange(N))
    np.testing.assert_allclose(rec.base.theta_rad, 0.3)
    np.testing.assert_allclose(rec.base.v_mps, 0.3)
    np.testing.assert_allclose(rec.base.omega_rad_s, 0.1)
    assert rec.ee_pose is not None and rec.ee_pose.T.shape == (N, 4, 4)
    R = rec.ee_pose.T[0, :3, :3]
    np.testing.assert_allclose(
        R, [[np.cos(0.3), -np.sin(0.3), 0], [np.sin(0.3), np.cos(0.3), 0], [0, 0, 1]], atol=1e-12
    )
    np.testing.assert_allclose(rec.ee_pose.T[4, :3, 3], [4.0, 2.0, 0.5])
    np.testing.assert_allclose(np.diff(rec.arm.t_s), 0.02, atol=1e-9)


def test_non_finite_odometry(tmp_path: Path) -> None:
    path = write_ros2(tmp_path / "bag", StoragePlugin.SQLITE3, odom_x=np.inf)
    with pytest.raises(BadLogError, match=r"/odom: sample 0 has pose\.position\.x = inf"):
        read_recording(path)


def test_joy_with_too_few_axes(tmp_path: Path) -> None:
    store = get_typestore(Stores.ROS2_HUMBLE)
    path = tmp_path / "joy"
    with Writer2(path, version=8) as w:
        conn = w.add_connection("/spacenav/joy", "sensor_msgs/msg/Joy", typestore=store)
        msg = store.types["sensor_msgs/msg/Joy"](
            header=_header(store, 1.0), axes=np.zeros(3, np.float32), buttons=np.zeros(0, np.int32)
        )
        w.write(conn, 1, store.serialize_cdr(msg, conn.msgtype))
    with pytest.raises(
        BadLogError, match=r"/spacenav/joy: message 0 has 3 axes; expected at least 6"
    ):
        read_recording(path)


def _transform(store, t_s: float, parent: str, child: str, xy: tuple[float, float], yaw: float):
    """parent -> child, a planar transform; a NaN yaw: an all-zero quaternion."""
    T = store.types
    rotation = _quat(store, yaw)
    if np.isnan(yaw):
        rotation = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=0.0)
    return T["geometry_msgs/msg/TransformStamped"](
        header=_header(store, t_s, parent),
        child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=_vec(store, *xy, 0.0), rotation=rotation
        ),
    )


def _planar(x: float, y: float, yaw: float) -> np.ndarray:
    return np.array([[np.cos(yaw), -np.sin(yaw), x], [np.sin(yaw), np.cos(yaw), y], [0, 0, 1]])


_Fixed = list[tuple[str, str, tuple[float, float], float]]
_LATE = 3  # the /tf_static after this many /tf, when not first


def _tf_chain_bag(path: Path, fixed: _Fixed, static_first: bool) -> Path:
    """A ROS 2 bag: odom -> base_footprint on /tf at every step, ``fixed`` on /tf_static
    (first, or after _LATE steps), with commands and joint states."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    with Writer2(path, version=8) as w:
        conns = {
            name: w.add_connection(name, msgtype, typestore=store)
            for name, msgtype in (
                ("/spacenav/twist", "geometry_msgs/msg/Twist"),
                ("/joint_states", "sensor_msgs/msg/JointState"),
                ("/tf", "tf2_msgs/msg/TFMessage"),
                ("/tf_static", "tf2_msgs/msg/TFMessage"),
            )
        }

        def static(t: float) -> None:
            msg = T["tf2_msgs/msg/TFMessage"](
                transforms=[_transform(store, t, *f) for f in [*fixed, ("map", "odom", (9, 9), 1)]]
            )
            w.write(
                conns["/tf_static"],
                round(t * 1e9),
                store.serialize_cdr(msg, "tf2_msgs/msg/TFMessage"),
            )

        for k in range(N):
            t = 1.0 + 0.01 * k
            if k == (0 if static_first else _LATE):
                static(t)
            twist = T["geometry_msgs/msg/Twist"](
                linear=_vec(store, 0.1, 0, 0), angular=_vec(store, 0, 0, 0)
            )
            tf = T["tf2_msgs/msg/TFMessage"](
                transforms=[
                    _transform(store, t, "odom", "base_footprint", (0.1 * k, 1.0), yaw_at(k))
                ]
            )
            for name, msg in (
                ("/spacenav/twist", twist),
                ("/joint_states", _joint_state(store, t, ARM + WHEELS, [0.1] * 9)),
                ("/tf", tf),
            ):
                w.write(
                    conns[name], round(t * 1e9) + 1, store.serialize_cdr(msg, conns[name].msgtype)
                )
    return path


@pytest.mark.parametrize("static_first", [True, False])
def test_a_base_below_tf_by_tf_static_is_composed(tmp_path: Path, static_first: bool) -> None:
    """odom -> base_footprint on /tf, base_footprint -> mount -> base_link on /tf_static (as
    robot_state_publisher publishes fixed joints): the base pose is their composition, from
    the first /tf after the /tf_static."""
    fixed = [
        ("base_footprint", "mount", (0.1, -0.05), 0.2),
        ("mount", "base_link", (0.3, 0.0), -0.5),
    ]
    path = _tf_chain_bag(tmp_path / "bag", fixed, static_first)
    rec = read_recording(path)
    assert rec.base is not None and rec.base.topic == "/tf"
    assert (rec.base.frame_id, rec.base.child_frame_id) == ("odom", "base_link")
    first = 0 if static_first else _LATE
    assert rec.base.x_m.size == N - first
    mount = _planar(*fixed[0][2], fixed[0][3]) @ _planar(*fixed[1][2], fixed[1][3])
    for i, k in enumerate(range(first, N)):
        expected = _planar(0.1 * k, 1.0, yaw_at(k)) @ mount
        np.testing.assert_allclose([rec.base.x_m[i], rec.base.y_m[i]], expected[:2, 2], atol=1e-12)
        yaw = np.arctan2(expected[1, 0], expected[0, 0])
        assert np.angle(np.exp(1j * (rec.base.theta_rad[i] - yaw))) == pytest.approx(0, abs=1e-12)


def test_a_bad_quaternion_on_the_tf_static_chain_is_one_line(tmp_path: Path) -> None:
    """A fixed transform of the base's chain with an all-zero quaternion is an error naming
    /tf_static and the transform, in both readers; one off the chain (map -> x) is not."""
    fixed = [("base_footprint", "mount", (0.1, -0.05), 0.2), ("mount", "base_link", (0, 0), np.nan)]
    path = _tf_chain_bag(tmp_path / "bag", fixed, static_first=True)
    match = (
        r"/tf_static: the transform mount -> base_link \(on base_link's chain\): the "
        r"orientation quaternion is all zero; expected a unit quaternion"
    )
    with pytest.raises(BadLogError, match=match) as whole:
        read_recording(path)
    assert "\n" not in str(whole.value)
    with pytest.raises(BadLogError, match=match), open_recording(path, beside=tmp_path / "out"):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]  # no rows folder left
    off_chain = [fixed[0], ("mount", "base_link", (0.3, 0.0), -0.5), ("map", "x", (0, 0), np.nan)]
    rec = read_recording(_tf_chain_bag(tmp_path / "fine", off_chain, static_first=True))
    assert rec.base is not None and rec.base.child_frame_id == "base_link"


@pytest.mark.parametrize(
    ("fixed", "closing"),
    [
        ([("A", "base_link", (0.1, 0.0), 0.2), ("base_link", "A", (0.0, 0.0), 0.0)],
         "the transform base_link -> A closes a cycle at frame 'base_link'"),
        ([("A", "base_link", (0.1, 0.0), 0.2), ("A", "A", (0.0, 0.0), 0.0)],
         "the transform A -> A closes a cycle at frame 'A'"),
    ],
)  # fmt: skip
def test_a_cycle_on_the_tf_static_chain_is_one_line(
    tmp_path: Path, fixed: _Fixed, closing: str
) -> None:
    """A /tf_static chain above the base frame that comes back on itself (A -> base_link with
    base_link -> A, or A -> A) is an error naming the file, /tf_static and the frame where it
    closes, in both readers (it looped for ever), leaving no rows folder."""
    path = _tf_chain_bag(tmp_path / "bag", fixed, static_first=False)
    options = ReadOptions(base_from=BaseFrom.TF)
    with pytest.raises(
        BadLogError, match=f"^{re.escape(f'{path}: /tf_static: {closing}')}"
    ) as whole:
        read_recording(path, options)
    assert "\n" not in str(whole.value)
    with (
        pytest.raises(BadLogError, match=re.escape(f"/tf_static: {closing}")),
        open_recording(path, options, beside=tmp_path / "out"),
    ):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


def test_a_cycle_on_the_tf_static_chain_through_replay(tmp_path: Path) -> None:
    """`coordtool replay --base-from tf` on a bag whose /tf_static chain has a cycle: one
    line, exit 1, no result folder."""
    fixed: _Fixed = [("A", "base_link", (0.1, 0.0), 0.2), ("base_link", "A", (0.0, 0.0), 0.0)]
    path = _tf_chain_bag(tmp_path / "bag", fixed, static_first=True)
    out = tmp_path / "out"
    proc = run_cli("replay", path, "--out", out, "--base-from", "tf", timeout=120)
    assert_one_line_error(proc, str(path), "/tf_static", "closes a cycle at frame 'base_link'")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
