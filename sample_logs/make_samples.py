"""Make sample_logs/: one simulated teleoperation session as MCAP, ROS 1 bag and ROS 2 bag.

Run from the repository root: ``.venv/bin/python sample_logs/make_samples.py``. The output
is reproducible: a seeded simulation, seeded noise and transport delays, fixed epoch.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_typestore

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.trace import ControllerTrace
from coordtool.logs.rosmsg import quaternion_from_rpy
from coordtool.results.directory import run
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot

HERE = Path(__file__).parent
EPOCH_NS = 1_700_000_000 * 10**9  # 2023-11-14 22:13:20 UTC: realistic stamps
DURATION_S, SEED, BLOCK = 10.0, 1, (4.0, 5.0)
RATES_HZ = {"/joint_states": 100, "/odom": 50, "/spacenav/twist": 60}
NOISE = {"base_noise_m": 0.0005, "base_noise_rad": 0.001, "joint_noise_rad": 0.0002}
JOINTS, ODOM, TWIST = (
    "sensor_msgs/msg/JointState",
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/TwistStamped",
)


@dataclass(frozen=True, slots=True)
class Session:
    """The recorded robot (one controller's run) and the operator's twists."""

    trace: ControllerTrace
    t_cmd_s: np.ndarray
    twist: np.ndarray


def simulate_session(robot: MobileManipulator) -> Session:
    """The spaceball scenario with measurement noise and a base blockage; perceptive control."""
    scenario = load_scenario("spaceball")
    plant = replace(scenario.plant, **NOISE)
    events = (BlockEvent(BlockTarget.BASE, *BLOCK),)
    inputs = build_inputs(scenario, robot, duration_s=DURATION_S, seed=SEED, events=events)
    result = run(robot, plant, scenario.controller, inputs)
    trace = next(tr for tr in result.traces if tr.controller == "perceptive")
    t_cmd = np.arange(0.0, DURATION_S, 1.0 / RATES_HZ["/spacenav/twist"])
    twist = inputs.commands.sample(t_cmd)
    return Session(trace, np.append(t_cmd, DURATION_S), np.vstack([twist, np.zeros(6)]))


def _stamp(store: object, t_ns: int) -> object:
    Time = store.types["builtin_interfaces/msg/Time"]  # type: ignore[attr-defined]
    return Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)


def messages(
    session: Session, store: object, robot: MobileManipulator, ros1: bool
) -> Iterator[tuple[int, str, str, object]]:
    """(log time ns, topic, type, message) in log-time order; stamps are the sample times."""
    T = store.types  # type: ignore[attr-defined]
    extra = {"seq": 0} if ros1 else {}

    def header(t_ns: int, frame: str) -> object:
        return T["std_msgs/msg/Header"](stamp=_stamp(store, t_ns), frame_id=frame, **extra)

    tr, rng = session.trace, np.random.default_rng(SEED)
    names = [*robot.joint_names, *robot.wheel_joint_names]
    dt = np.diff(tr.t_s, append=tr.t_s[-1])
    wheels = np.vstack([np.zeros(2), np.cumsum(tr.u[:-1, :2] * dt[:-1, None], axis=0)])
    out: list[tuple[int, str, str, object]] = []

    def at(t_s: float) -> tuple[int, int]:  # (stamp, log time with a 1-3 ms delay)
        stamp = EPOCH_NS + round(t_s * 1e9)
        return stamp, stamp + int(rng.uniform(1e6, 3e6))

    n = robot.n_joints
    for k in range(tr.steps):
        stamp, log = at(float(tr.t_s[k]))
        out.append(
            (
                log,
                "/joint_states",
                JOINTS,
                T[JOINTS](
                    header=header(stamp, ""),
                    name=names,
                    position=np.concatenate([tr.q[k], wheels[k]]),
                    velocity=np.concatenate([tr.u[k, 2 : 2 + n], tr.u[k, :2]]),
                    effort=np.zeros(0),
                ),
            )
        )
    step = RATES_HZ["/joint_states"] // RATES_HZ["/odom"]
    P, Q, V = (
        T["geometry_msgs/msg/Point"],
        T["geometry_msgs/msg/Quaternion"],
        T["geometry_msgs/msg/Vector3"],
    )
    zero_cov = np.zeros(36)
    for k in range(0, tr.steps, step):
        stamp, log = at(float(tr.t_s[k]))
        x, y, th = tr.base[k]
        j = max(k - step, 0)
        span = max(float(tr.t_s[k] - tr.t_s[j]), 1e-9)
        v = float(np.hypot(*(tr.base[k, :2] - tr.base[j, :2]))) / span if k else 0.0
        w = float(tr.base[k, 2] - tr.base[j, 2]) / span if k else 0.0
        q = quaternion_from_rpy(0.0, 0.0, float(th))
        pose = T["geometry_msgs/msg/Pose"](
            position=P(x=x, y=y, z=0.0), orientation=Q(x=q[0], y=q[1], z=q[2], w=q[3])
        )
        twist = T["geometry_msgs/msg/Twist"](
            linear=V(x=v, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=w)
        )
        out.append(
            (
                log,
                "/odom",
                ODOM,
                T[ODOM](
                    header=header(stamp, "odom"),
                    child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=zero_cov),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=twist, covariance=zero_cov
                    ),
                ),
            )
        )
    for t, tw in zip(session.t_cmd_s, session.twist, strict=True):
        stamp, log = at(float(t))
        out.append(
            (
                log,
                "/spacenav/twist",
                TWIST,
                T[TWIST](
                    header=header(stamp, "world"),
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=V(x=tw[0], y=tw[1], z=tw[2]), angular=V(x=tw[3], y=tw[4], z=tw[5])
                    ),
                ),
            )
        )
    yield from sorted(out, key=lambda m: m[0])


def write_mcap(path: Path, msgs: list, store: object) -> None:
    """A ROS 2 MCAP file (zstd chunks) with embedded ros2msg definitions."""
    with path.open("wb") as f:
        w = McapWriter(f, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="coordtool sample_logs")
        channels: dict[str, int] = {}
        for log, topic, msgtype, msg in msgs:
            if topic not in channels:
                text = store.generate_msgdef(msgtype, ros_version=2)[0]  # type: ignore[attr-defined]
                schema = w.register_schema(msgtype, "ros2msg", text.encode())
                channels[topic] = w.register_channel(topic, "cdr", schema)
            data = store.serialize_cdr(msg, msgtype)  # type: ignore[attr-defined]
            w.add_message(channels[topic], log, bytes(data), log)
        w.finish()


def write_ros1(path: Path, msgs: list, store: object) -> None:
    """A ROS 1 bag (uncompressed)."""
    with Ros1Writer(path) as w:
        conns: dict[str, object] = {}
        for log, topic, msgtype, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
            w.write(conns[topic], log, store.serialize_ros1(msg, msgtype))  # type: ignore


def write_ros2(path: Path, msgs: list, store: object) -> None:
    """A ROS 2 bag folder, sqlite3 storage."""
    with Ros2Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        conns: dict[str, object] = {}
        for log, topic, msgtype, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
            w.write(conns[topic], log, store.serialize_cdr(msg, msgtype))  # type: ignore


OUTPUTS: dict[str, tuple[Stores, Callable[[Path, list, object], None]]] = {
    "spaceball.mcap": (Stores.ROS2_HUMBLE, write_mcap),
    "spaceball.bag": (Stores.ROS1_NOETIC, write_ros1),
    "spaceball_ros2": (Stores.ROS2_HUMBLE, write_ros2),
}


def main() -> None:
    """Write every sample log, replacing old ones."""
    robot = load_robot()
    session = simulate_session(robot)
    for name, (store_id, write) in OUTPUTS.items():
        store = get_typestore(store_id)
        path = HERE / name
        if path.is_dir():
            shutil.rmtree(path)
        path.unlink(missing_ok=True)
        write(
            path, list(messages(session, store, robot, ros1=store_id is Stores.ROS1_NOETIC)), store
        )
        size = (
            sum(p.stat().st_size for p in path.rglob("*")) if path.is_dir() else path.stat().st_size
        )
        print(f"wrote {path} ({size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
