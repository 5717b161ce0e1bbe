"""One simulated session written as other robots record it (rosbags and mcap, not coordtool).

The plain shape is the sample logs' one: world-aligned TwistStamped on /spacenav/twist,
arm and wheels on /joint_states, /odom, header stamps from a wall-clock epoch. Every other
shape holds the same motion: sim time from 0, other joint names, wheels and no odometry,
split joint topics, MoveIt Servo twists in the base or tool frame, /tf instead of /odom,
unstamped twists.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.trace import ControllerTrace
from coordtool.results.directory import run
from coordtool.scenarios import build_inputs, load_scenario

EPOCH_NS = 1_700_000_000 * 10**9
JOY = "sensor_msgs/msg/Joy"
JOY_SCALE = np.repeat([0.1, 0.3], 3)  # coordtool's default JoyScale: m/s, rad/s per unit
JOINTS, ODOM, TWIST, TWIST_STAMPED, TF = (
    "sensor_msgs/msg/JointState",
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/Twist",
    "geometry_msgs/msg/TwistStamped",
    "tf2_msgs/msg/TFMessage",
)
TURNING_EFFICIENCY = 0.8  # the default plant's: what a skid-steer base's wheels overstate


@dataclass(frozen=True, slots=True)
class Session:
    """The recorded robot (the perceptive controller's run) and the operator's twists."""

    trace: ControllerTrace
    t_cmd_s: np.ndarray
    twist: np.ndarray  # (K, 6) world-aligned


def simulate_session(
    robot: MobileManipulator,
    duration_s: float = 6.0,
    seed: int = 1,
    block: tuple[float, float] | None = (2.5, 3.5),
    cmd_rate_hz: float = 50.0,
) -> Session:
    """The spaceball scenario on the default plant, perceptive control, commands resampled."""
    scenario = load_scenario("spaceball")
    events = () if block is None else (BlockEvent(BlockTarget.BASE, *block),)
    inputs = build_inputs(scenario, robot, duration_s=duration_s, seed=seed, events=events)
    result = run(robot, scenario.plant, scenario.controller, inputs)
    trace = next(tr for tr in result.traces if tr.controller == "perceptive")
    t_cmd = np.arange(0.0, duration_s - 1e-9, 1.0 / cmd_rate_hz)
    twist = inputs.commands.sample(t_cmd)
    return Session(trace, np.append(t_cmd, duration_s), np.vstack([twist, np.zeros(6)]))


@dataclass(frozen=True, slots=True)
class Shape:
    """How a robot records: topics, names, clocks, frames.

    Attributes:
        arm_names, wheel_names: the log's joint names (the robot's order).
        joint_topics: one topic for all joints, or (arm topic, wheel topic).
        stamp_clock: "epoch" (wall clock) or "sim" (simulated time from 0).
        log_clock: the recorder's clock, "epoch" or "sim".
        zero_stamps: header stamps left at zero on these topics.
        zero_every: on the zero_some topics, every zero_every-th stamp is zero (a driver's
            glitch), the others not.
        arm_copy_topic: a second topic carrying the arm joints too (or None).
        odom: whether /odom is recorded.
        tf_parent: parent frame of the base in /tf ("odom", "map"), or None for no /tf.
        base_frame: the base's frame: odometry's child frame, its child frame in /tf.
        command_topic, command_type: the operator's twists (Twist or TwistStamped).
        command_frame: "world", "base" or "tool": the frame the twists are expressed in.
        command_frame_id: header frame_id of stamped twists.
        storage: "mcap" (ROS 2 MCAP), "ros1" (bag), "ros2" (sqlite3 bag folder).
        rates_hz: joint states, odometry and tf rates (divisors of the control rate).
    """

    arm_names: tuple[str, ...] = tuple(f"arm_joint_{i}" for i in range(1, 8))
    wheel_names: tuple[str, ...] = ("left_wheel_joint", "right_wheel_joint")
    joint_topics: tuple[str, ...] = ("/joint_states",)
    stamp_clock: str = "epoch"
    log_clock: str = "epoch"
    zero_stamps: tuple[str, ...] = ()
    zero_some: tuple[str, ...] = ()
    zero_every: int = 50
    arm_copy_topic: str | None = None
    odom: bool = True
    tf_parent: str | None = None
    base_frame: str = "base_link"
    command_topic: str = "/spacenav/twist"
    command_type: str = TWIST_STAMPED
    command_frame: str = "world"
    command_frame_id: str = "world"
    storage: str = "mcap"
    extra_joints: tuple[str, ...] = ()
    rates_hz: tuple[int, int, int] = (100, 50, 50)


PLAIN = Shape()
SHAPES: dict[str, Shape] = {
    "plain": PLAIN,
    "sim-time": replace(PLAIN, stamp_clock="sim", log_clock="epoch"),
    "sim-clock": replace(PLAIN, stamp_clock="sim", log_clock="sim", storage="ros2"),
    "zero-stamps": replace(PLAIN, zero_stamps=("/spacenav/twist",), storage="ros1"),
    "some-zero-stamps": replace(PLAIN, zero_some=("/joint_states",)),
    "other-names": replace(
        PLAIN,
        arm_names=tuple(f"arm_{i}_joint" for i in range(1, 8)),
        wheel_names=("wheel_left_joint", "wheel_right_joint"),
        extra_joints=("head_1_joint", "head_2_joint", "torso_lift_joint"),
    ),
    "prefixed-names": replace(
        PLAIN,
        arm_names=tuple(f"mm/arm_joint_{i}" for i in range(1, 8)),
        wheel_names=("mm/left_wheel_joint", "mm/right_wheel_joint"),
    ),
    "wheels-only": replace(PLAIN, odom=False),
    "two-arm-topics": replace(
        PLAIN,
        joint_topics=("/arm_controller/joint_states", "/base_controller/joint_states"),
        arm_copy_topic="/teleop/joint_states",
    ),
    "split-joints": replace(
        PLAIN, joint_topics=("/arm_controller/joint_states", "/base_controller/joint_states")
    ),
    "servo-base": replace(
        PLAIN,
        command_topic="/servo_node/delta_twist_cmds",
        command_frame="base",
        command_frame_id="base_link",
    ),
    "servo-tool": replace(
        PLAIN,
        command_topic="/servo_node/delta_twist_cmds",
        command_frame="tool",
        command_frame_id="ee_link",
        storage="ros2",
    ),
    "tf-odom": replace(PLAIN, odom=False, tf_parent="odom", storage="ros1"),
    "tf-map": replace(PLAIN, odom=False, tf_parent="map"),
    # a base frame of another name, the twists in it, no odometry, wheels it does not name
    # as the robot does (replayed with --base-frame mm/base_link)
    "named-base": replace(
        PLAIN,
        odom=False,
        tf_parent="odom",
        base_frame="mm/base_link",
        wheel_names=("mm/left_wheel_joint", "mm/right_wheel_joint"),
        command_topic="/servo_node/delta_twist_cmds",
        command_frame="base",
        command_frame_id="mm/base_link",
    ),
    "twist-unstamped": replace(PLAIN, command_type=TWIST, storage="ros1"),
    "joy-ros1": replace(PLAIN, command_topic="/spacenav/joy", command_type=JOY, storage="ros1"),
    "joy-ros2": replace(PLAIN, command_topic="/spacenav/joy", command_type=JOY, storage="ros2"),
}

STORES = {"mcap": Stores.ROS2_HUMBLE, "ros2": Stores.ROS2_HUMBLE, "ros1": Stores.ROS1_NOETIC}


def _quat(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2))


def _quat_of(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd)."""
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return float(x), float(y), float(z), float(w)


def wheel_angles(base: np.ndarray, robot: MobileManipulator, efficiency: float) -> np.ndarray:
    """(N, 2) left, right wheel angles [rad] an encoder reads along the base path (N, 3).

    The inverse of integrating d = r (phi_l + phi_r) / 2 along the mid-step heading and
    theta = eta r (phi_r - phi_l) / W: a skid-steer base's wheels turn 1 / eta more than
    its yaw says.
    """
    x, y, th = base.T
    mid = (th[1:] + th[:-1]) / 2
    dd = np.diff(x) * np.cos(mid) + np.diff(y) * np.sin(mid)
    d = np.concatenate([[0.0], np.cumsum(dd)])
    r, W = robot.wheel_radius, robot.track_width
    diff = (th - th[0]) * W / (efficiency * r)
    total = 2 * d / r
    return np.column_stack([(total - diff) / 2, (total + diff) / 2])


def _rotations(session: Session, robot: MobileManipulator, frame: str) -> np.ndarray:
    """(K, 3, 3) R_world_frame at each command: the latest measurement at or before it."""
    tr = session.trace
    k = np.clip(np.searchsorted(tr.t_s, session.t_cmd_s + 1e-6, side="right") - 1, 0, None)
    if frame == "world":
        return np.broadcast_to(np.eye(3), (k.size, 3, 3))
    if frame == "base":
        c, s = np.cos(tr.base[k, 2]), np.sin(tr.base[k, 2])
        R = np.zeros((k.size, 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        return R
    return np.stack([robot.fk(tr.base[i], tr.q[i])[:3, :3] for i in k])


def messages(
    session: Session, robot: MobileManipulator, shape: Shape, store: object
) -> Iterator[tuple[int, str, str, object]]:
    """(log time [ns], topic, type, message) in log-time order."""
    T = store.types  # type: ignore[attr-defined]
    ros1 = shape.storage == "ros1"
    extra = {"seq": 0} if ros1 else {}
    rng = np.random.default_rng(7)
    stamp0 = 0 if shape.stamp_clock == "sim" else EPOCH_NS
    log0 = 0 if shape.log_clock == "sim" else EPOCH_NS + 123_456_789

    counts: dict[str, int] = {}

    def header(topic: str, stamp_ns: int, frame: str) -> object:
        counts[topic] = counts.get(topic, 0) + 1
        glitch = topic in shape.zero_some and counts[topic] % shape.zero_every == 0
        t = 0 if topic in shape.zero_stamps or glitch else stamp_ns
        Time = T["builtin_interfaces/msg/Time"]
        stamp = Time(sec=t // 10**9, nanosec=t % 10**9)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame, **extra)

    def at(t_s: float) -> tuple[int, int]:
        dt_ns = round(t_s * 1e9)
        return stamp0 + dt_ns, log0 + dt_ns + int(rng.uniform(1e6, 3e6))

    tr = session.trace
    out: list[tuple[int, str, str, object]] = []
    wheels = wheel_angles(tr.base, robot, TURNING_EFFICIENCY)
    dt = np.diff(tr.t_s)
    wheel_rate = np.vstack([np.diff(wheels, axis=0) / dt[:, None], np.zeros(2)])
    n = robot.n_joints
    j_rate, o_rate, tf_rate = shape.rates_hz
    every = round(1.0 / (float(np.median(dt)) * j_rate))
    groups: list[tuple[str, list[str], tuple[np.ndarray, np.ndarray]]]
    extra_q = np.zeros(len(shape.extra_joints))
    for k in range(0, tr.steps, every):
        stamp, log = at(float(tr.t_s[k]))
        arm = (list(shape.arm_names), tr.q[k], tr.u[k, 2 : 2 + n])
        base = (list(shape.wheel_names), wheels[k], wheel_rate[k])
        if len(shape.joint_topics) == 1:
            groups = [
                (
                    shape.joint_topics[0],
                    [*shape.extra_joints, *arm[0], *base[0]],
                    (
                        np.concatenate([extra_q, arm[1], base[1]]),
                        np.concatenate([extra_q, arm[2], base[2]]),
                    ),
                )
            ]
        else:
            groups = [
                (shape.joint_topics[0], arm[0], (arm[1], arm[2])),
                (shape.joint_topics[1], base[0], (base[1], base[2])),
            ]
        if shape.arm_copy_topic is not None:
            groups.append((shape.arm_copy_topic, arm[0], (arm[1], arm[2])))
        for topic, names, (q, qd) in groups:
            msg = T[JOINTS](
                header=header(topic, stamp, ""),
                name=names,
                position=np.asarray(q, float),
                velocity=np.asarray(qd, float),
                effort=np.zeros(0),
            )
            out.append((log, topic, JOINTS, msg))
    P, Q, V = (
        T["geometry_msgs/msg/Point"],
        T["geometry_msgs/msg/Quaternion"],
        T["geometry_msgs/msg/Vector3"],
    )
    if shape.odom:
        step = round(1.0 / (float(np.median(dt)) * o_rate))
        zero_cov = np.zeros(36)
        for k in range(0, tr.steps, step):
            stamp, log = at(float(tr.t_s[k]))
            x, y, th = tr.base[k]
            qx, qy, qz, qw = _quat(float(th))
            pose = T["geometry_msgs/msg/Pose"](
                position=P(x=x, y=y, z=0.0), orientation=Q(x=qx, y=qy, z=qz, w=qw)
            )
            twist = T["geometry_msgs/msg/Twist"](
                linear=V(x=0.0, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=0.0)
            )
            out.append(
                (
                    log,
                    "/odom",
                    ODOM,
                    T[ODOM](
                        header=header("/odom", stamp, "odom"),
                        child_frame_id=shape.base_frame,
                        pose=T["geometry_msgs/msg/PoseWithCovariance"](
                            pose=pose, covariance=zero_cov
                        ),
                        twist=T["geometry_msgs/msg/TwistWithCovariance"](
                            twist=twist, covariance=zero_cov
                        ),
                    ),
                )
            )
    if shape.tf_parent is not None:
        step = round(1.0 / (float(np.median(dt)) * tf_rate))
        tf_type = TF
        for k in range(0, tr.steps, step):
            stamp, log = at(float(tr.t_s[k]))
            x, y, th = tr.base[k]
            qx, qy, qz, qw = _quat(float(th))
            base_tf = T["geometry_msgs/msg/TransformStamped"](
                header=header("/tf", stamp, shape.tf_parent),
                child_frame_id=shape.base_frame,
                transform=T["geometry_msgs/msg/Transform"](
                    translation=V(x=x, y=y, z=0.0), rotation=Q(x=qx, y=qy, z=qz, w=qw)
                ),
            )
            # other transforms in the same message, as robot_state_publisher adds them
            ee = robot.fk(tr.base[k], tr.q[k])
            ex, ey, ez, ew = _quat_of(ee[:3, :3])
            arm_tf = T["geometry_msgs/msg/TransformStamped"](
                header=header("/tf", stamp, shape.base_frame),
                child_frame_id="arm_link_1",
                transform=T["geometry_msgs/msg/Transform"](
                    translation=V(x=0.2, y=0.0, z=0.6), rotation=Q(x=ex, y=ey, z=ez, w=ew)
                ),
            )
            out.append((log, "/tf", tf_type, T[tf_type](transforms=[arm_tf, base_tf])))
    R = _rotations(session, robot, shape.command_frame)
    local = np.concatenate(
        [
            np.einsum("nji,nj->ni", R, session.twist[:, :3]),
            np.einsum("nji,nj->ni", R, session.twist[:, 3:]),
        ],
        axis=1,
    )
    for t, tw in zip(session.t_cmd_s, local, strict=True):
        stamp, log = at(float(t))
        twist = T[TWIST](linear=V(x=tw[0], y=tw[1], z=tw[2]), angular=V(x=tw[3], y=tw[4], z=tw[5]))
        if shape.command_type == JOY:
            axes = np.append(tw / JOY_SCALE, 0.0).astype(np.float32)  # a 7th, unused axis
            head = header(shape.command_topic, stamp, shape.command_frame_id)
            msg = T[JOY](header=head, axes=axes, buttons=np.zeros(2, np.int32))
        elif shape.command_type == TWIST:
            msg = twist
        else:
            frame = shape.command_frame_id
            msg = T[TWIST_STAMPED](header=header(shape.command_topic, stamp, frame), twist=twist)
        out.append((log, shape.command_topic, shape.command_type, msg))
    yield from sorted(out, key=lambda m: m[0])


def write_log(folder: Path, name: str, session: Session, robot: MobileManipulator) -> Path:
    """Write one shape of the session; the path of the log (file or bag folder)."""
    shape = SHAPES[name]
    store = get_typestore(STORES[shape.storage])
    if TF not in store.types:  # ROS 1 Noetic's tf2_msgs, missing from rosbags' store
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF))
    msgs = list(messages(session, robot, shape, store))
    if shape.storage == "mcap":
        path = folder / f"{name}.mcap"
        with path.open("wb") as f:
            w = McapWriter(f, compression=CompressionType.ZSTD)
            w.start(profile="ros2", library="another robot's recorder")
            channels: dict[str, int] = {}
            for log, topic, msgtype, msg in msgs:
                if topic not in channels:
                    text = store.generate_msgdef(msgtype, ros_version=2)[0]  # type: ignore[attr-defined]
                    schema = w.register_schema(msgtype, "ros2msg", text.encode())
                    channels[topic] = w.register_channel(topic, "cdr", schema)
                data = store.serialize_cdr(msg, msgtype)  # type: ignore[attr-defined]
                w.add_message(channels[topic], log, bytes(data), log)
            w.finish()
        return path
    if shape.storage == "ros1":
        path = folder / f"{name}.bag"
        with Ros1Writer(path) as w1:
            conns: dict[str, object] = {}
            for log, topic, msgtype, msg in msgs:
                if topic not in conns:
                    conns[topic] = w1.add_connection(topic, msgtype, typestore=store)
                w1.write(conns[topic], log, store.serialize_ros1(msg, msgtype))  # type: ignore
        return path
    path = folder / name
    with Ros2Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w2:
        conns2: dict[str, object] = {}
        for log, topic, msgtype, msg in msgs:
            if topic not in conns2:
                conns2[topic] = w2.add_connection(topic, msgtype, typestore=store)
            w2.write(conns2[topic], log, store.serialize_cdr(msg, msgtype))  # type: ignore
    return path
