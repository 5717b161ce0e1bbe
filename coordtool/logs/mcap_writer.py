"""Write a simulated or replayed run as a ROS 2 (CDR) MCAP that Foxglove and PlotJuggler open."""

from __future__ import annotations

import contextlib
import heapq
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2 import __version__ as mcap_ros2_version

from coordtool.errors import BadResultError
from coordtool.logs.rosmsg import WRITTEN_TYPES, message_definition
from coordtool.logs.run_layouts import (
    joint_state_layout,
    odometry_layout,
    pose_stamped_layout,
    quaternions_from_matrices,
    quaternions_from_rpy,
    string_message,
    tf_layout,
    twist_layout,
)

if TYPE_CHECKING:
    import pandas as pd

    from coordtool.commands import CommandStream
    from coordtool.kinematics import MobileManipulator

__all__ = ["WORLD_FRAME", "write_run_log"]

WORLD_FRAME = "world"
_NS = 1_000_000_000
_POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")
_BLOCK = 512  # steps packed at a time: memory stays bounded by a block, not the run
_LIBRARY = f"coordtool (hand-packed CDR; mcap-ros2-support/{mcap_ros2_version} schemas)"


@dataclass(frozen=True, slots=True)
class _ControllerRun:
    """The rows of one controller, as arrays (pandas rows are too slow to iterate).

    Attributes:
        name: controller name, the topic namespace and frame prefix.
        t_ns: (K,) step times [ns].
        ee: (K, 6) measured end-effector pose x y z [m], roll pitch yaw [rad].
        ee_d: (K, 6) reference end-effector pose.
        u: (K, 2 + n) commands u_l, u_r [rad/s], u_1..u_n [rad/s].
        base: (K, 3) measured base x [m], y [m], theta [rad].
        q: (K, n) measured arm joints [rad].
    """

    name: str
    t_ns: np.ndarray
    ee: np.ndarray
    ee_d: np.ndarray
    u: np.ndarray
    base: np.ndarray
    q: np.ndarray


def _split(timeseries: pd.DataFrame, n_joints: int, t0_ns: int) -> list[_ControllerRun]:
    q_cols = [f"q_{i}" for i in range(1, n_joints + 1)]
    u_cols = ["u_l", "u_r"] + [f"u_{i}" for i in range(1, n_joints + 1)]
    need = ["controller", "t", *_POSE_COLUMNS, *(f"{c}_d" for c in _POSE_COLUMNS)]
    need += [*u_cols, "base_x", "base_y", "base_theta", *q_cols]
    if missing := [c for c in need if c not in timeseries.columns]:
        raise BadResultError(f"timeseries lacks columns {', '.join(missing)}; see DESIGN.md")
    runs = []
    for name in dict.fromkeys(timeseries["controller"]):
        df = timeseries[timeseries["controller"] == name].sort_values("t", kind="stable")
        t = df["t"].to_numpy(float)
        runs.append(
            _ControllerRun(
                name=str(name),
                t_ns=t0_ns + np.round(t * _NS).astype(np.int64),
                ee=df[list(_POSE_COLUMNS)].to_numpy(float),
                ee_d=df[[f"{c}_d" for c in _POSE_COLUMNS]].to_numpy(float),
                u=df[u_cols].to_numpy(float),
                base=df[["base_x", "base_y", "base_theta"]].to_numpy(float),
                q=df[q_cols].to_numpy(float),
            )
        )
    return runs


def _wheel_positions(t_ns: np.ndarray, u_lr: np.ndarray) -> np.ndarray:
    """(K, 2) wheel angles [rad]: the commanded speeds integrated, each held over its step."""
    dt = np.diff(t_ns) / _NS
    out = np.zeros_like(u_lr)
    out[1:] = np.cumsum(u_lr[:-1] * dt[:, None], axis=0)
    return out


def _body_twist(t_ns: np.ndarray, base: np.ndarray) -> np.ndarray:
    """(K, 2) measured forward speed [m/s] and yaw rate [rad/s] by backward differences."""
    out = np.zeros((base.shape[0], 2))
    if base.shape[0] < 2:
        return out
    dt = np.diff(t_ns) / _NS
    dt[dt <= 0] = np.inf  # repeated times carry no motion
    dx, dy = np.diff(base[:, 0]), np.diff(base[:, 1])
    th = base[:-1, 2]
    out[1:, 0] = (dx * np.cos(th) + dy * np.sin(th)) / dt
    out[1:, 1] = np.diff(np.unwrap(base[:, 2])) / dt
    out[0] = out[1]
    return out


class _RunPacker:
    """Packs one controller's messages block by block (memory bounded by the block)."""

    def __init__(
        self,
        robot: MobileManipulator,
        run: _ControllerRun,
        channels: dict[str, int],
        block: int = _BLOCK,
    ) -> None:
        self.robot, self.run, self.block = robot, run, block
        ns, p = f"/{run.name}", f"{run.name}/"
        self.names = [*robot.joint_names, *robot.wheel_joint_names]
        self.wheels = _wheel_positions(run.t_ns, run.u[:, :2])
        self.twist = _body_twist(run.t_ns, run.base)
        links = robot.arm_link_poses(robot.home)
        root = links[0][1] if links and links[0][0] == "arm_root" else "arm_base_link"
        self.links = [(a, b) for a, b, _ in links if a != "arm_root"]
        model = robot.model
        self._model, self._data = model, model.createData()
        self._ids = [(model.getFrameId(a), model.getFrameId(b)) for a, b in self.links]
        frames = [(WORLD_FRAME, p + "base_link"), (p + "base_link", p + root)]
        frames += [(p + a, p + b) for a, b in self.links]
        self.layouts = {
            "js": joint_state_layout(self.names),
            "odom": odometry_layout(WORLD_FRAME, p + "base_link"),
            "pose": pose_stamped_layout(WORLD_FRAME),
            "tf": tf_layout(frames),
        }
        self.ch = [
            channels[f"{ns}/joint_states"],
            channels[f"{ns}/odom"],
            channels[f"{ns}/ee_pose"],
            channels[f"{ns}/ee_pose_desired"],
            channels["/tf"],
        ]
        self._start = -1
        self._msgs: list[np.ndarray] = []
        self._finite: list[np.ndarray] = []

    def messages(self, k: int) -> Iterator[tuple[int, np.ndarray]]:
        """(channel id, message bytes) of step k, in the order joint_states, odom, ee poses, tf."""
        if not (self._start <= k < self._start + self.block) or self._start < 0:
            self._pack(k - k % self.block)
        i = k - self._start
        js, odom, ee, ee_d, tf = self._msgs
        ok_ee, ok_ee_d = self._finite
        yield self.ch[0], js[i]
        yield self.ch[1], odom[i]
        if ok_ee[i]:  # a reference may be undefined before it starts
            yield self.ch[2], ee[i]
        if ok_ee_d[i]:
            yield self.ch[3], ee_d[i]
        yield self.ch[4], tf[i]

    def _pack(self, a: int) -> None:
        run, lay = self.run, self.layouts
        b = min(a + self.block, run.t_ns.size)
        t = run.t_ns[a:b]
        stamp = {"stamp_sec": t // _NS, "stamp_nsec": t % _NS}
        n = self.robot.n_joints
        js = lay["js"].pack(
            {
                **stamp,
                "position": np.hstack([run.q[a:b], self.wheels[a:b]]),
                "velocity": np.hstack([run.u[a:b, 2 : 2 + n], run.u[a:b, :2]]),
            }
        )
        x, y, th = run.base[a:b].T
        zeros = np.zeros_like(x)
        yaw = np.column_stack([zeros, zeros, th])
        odom_pose = np.column_stack([x, y, zeros, quaternions_from_rpy(yaw)])
        tw = self.twist[a:b]
        odom_twist = np.column_stack([tw[:, 0], zeros, zeros, zeros, zeros, tw[:, 1]])
        odom = lay["odom"].pack({**stamp, "pose": odom_pose, "twist": odom_twist})
        poses = []
        for rows in (run.ee[a:b], run.ee_d[a:b]):
            clean = np.nan_to_num(rows)
            poses.append(
                lay["pose"].pack(
                    {**stamp, "pose": np.hstack([clean[:, :3], quaternions_from_rpy(clean[:, 3:])])}
                )
            )
        self._finite = [np.all(np.isfinite(r), axis=1) for r in (run.ee[a:b], run.ee_d[a:b])]
        self._msgs = [js, odom, poses[0], poses[1], self._tf(a, b, stamp)]
        self._start = a

    def _tf(self, a: int, b: int, stamp: dict[str, np.ndarray]) -> np.ndarray:
        """world -> base_link -> arm root -> every arm link, all prefixed."""
        run, k = self.run, b - a
        x, y, th = run.base[a:b].T
        c, s = np.cos(th), np.sin(th)
        R = np.zeros((k, 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        cols: dict[str, np.ndarray] = {}
        cols["T0"] = np.column_stack([x, y, np.zeros(k), quaternions_from_matrices(R)])
        T_ba = self.robot.T_base_arm
        cols["T1"] = np.tile(
            np.concatenate([T_ba[:3, 3], quaternions_from_matrices(T_ba[None, :3, :3])[0]]), (k, 1)
        )
        T_pc = self._link_poses(run.q[a:b])  # (k, L, 4, 4)
        flat = T_pc.reshape(-1, 4, 4)
        quat = quaternions_from_matrices(flat[:, :3, :3]).reshape(k, -1, 4)
        for j in range(T_pc.shape[1]):
            cols[f"T{j + 2}"] = np.column_stack([T_pc[:, j, :3, 3], quat[:, j]])
        for i in range(2 + T_pc.shape[1]):
            cols[f"s{i}_sec"], cols[f"s{i}_nsec"] = stamp["stamp_sec"], stamp["stamp_nsec"]
        return self.layouts["tf"].pack(cols)

    def _link_poses(self, q: np.ndarray) -> np.ndarray:
        """(K, L, 4, 4) T_parent_child of every arm link for joints q (K, n)."""
        model, data, ids = self._model, self._data, self._ids
        needed = sorted({i for pair in ids for i in pair})
        at = {f: i for i, f in enumerate(needed)}
        world = np.empty((q.shape[0], len(needed), 4, 4))
        for k in range(q.shape[0]):
            pin.framesForwardKinematics(model, data, q[k])
            oMf = data.oMf
            for f, i in at.items():
                world[k, i] = oMf[f].homogeneous
        parents = world[:, [at[p] for p, _ in ids]]
        children = world[:, [at[c] for _, c in ids]]
        return np.linalg.inv(parents) @ children


def _events(
    commands: CommandStream, runs: list[_ControllerRun], t0_ns: int
) -> Iterator[tuple[int, int, int]]:
    """(t_ns, source, index) in time order; source 0 is the command stream, i + 1 run i.

    The command stream has one more sample than commands.t_s: the zero twist at t_end_s.
    """
    cmd_t = t0_ns + np.round(np.append(commands.t_s, commands.t_end_s) * _NS).astype(np.int64)
    times = [cmd_t, *(r.t_ns for r in runs)]
    return heapq.merge(*(_stream(src, t_ns) for src, t_ns in enumerate(times)))


def _topics(runs: list[_ControllerRun]) -> list[tuple[str, str]]:
    """(topic, type) of every channel, in the order they are registered."""
    out = [
        ("/robot_description", "std_msgs/msg/String"),
        ("/spacenav/twist", "geometry_msgs/msg/Twist"),
    ]
    for r in runs:
        ns = f"/{r.name}"
        out += [
            (f"{ns}/joint_states", "sensor_msgs/msg/JointState"),
            (f"{ns}/odom", "nav_msgs/msg/Odometry"),
            (f"{ns}/ee_pose", "geometry_msgs/msg/PoseStamped"),
            (f"{ns}/ee_pose_desired", "geometry_msgs/msg/PoseStamped"),
        ]
    return [*out, ("/tf", "tf2_msgs/msg/TFMessage")]


def _stream(src: int, t_ns: np.ndarray) -> Iterator[tuple[int, int, int]]:
    for k, t in enumerate(t_ns.tolist()):
        yield t, src, k


def write_run_log(
    path: str | Path,
    robot: MobileManipulator,
    timeseries: pd.DataFrame,
    commands: CommandStream,
    *,
    t0_ns: int = 0,
) -> Path:
    """Write a run as a ROS 2 MCAP, atomically (a temp file renamed at the end).

    Topics (DESIGN.md "Output contract"): ``/spacenav/twist``, ``/<controller>/joint_states``
    (arm then wheel joints; wheel angles integrated from u_l, u_r; velocities are the
    commands), ``/<controller>/odom`` (twist from the measured base motion),
    ``/<controller>/ee_pose``, ``/<controller>/ee_pose_desired``, ``/tf`` (frames prefixed
    ``<controller>/``) and ``/robot_description`` (the URDF, once).

    Messages are packed as CDR straight from numpy columns into fixed layouts (the
    strings of every type here are the same at every step), _BLOCK steps at a time, and
    written through mcap's Writer with the ros2msg definitions of rosmsg.message_definition
    (zstd chunks, CRCs), so a 10-minute run takes seconds and memory stays bounded.

    Args:
        path: the .mcap file to write.
        robot: the robot of the run (joint names, mount, link poses, URDF).
        timeseries: the run's DataFrame, one row per controller per step (DESIGN.md).
        commands: the operator command stream; the last twist is followed by a zero twist
            at commands.t_end_s, when the operator lets go.
        t0_ns: time [ns] of t = 0; every log time and stamp is t0_ns + t.

    Returns:
        The path written.

    Raises:
        BadResultError: the timeseries lacks columns.
    """
    path = Path(path)
    runs = _split(timeseries, robot.n_joints, t0_ns)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("wb") as f:
            writer = McapWriter(
                f, chunk_size=1024 * 1024, compression=CompressionType.ZSTD, enable_crcs=True
            )
            writer.start(profile="ros2", library=_LIBRARY)
            schemas = {
                t: writer.register_schema(t, "ros2msg", message_definition(t).encode())
                for t in WRITTEN_TYPES
            }
            channels = {
                topic: writer.register_channel(topic, "cdr", schemas[msgtype])
                for topic, msgtype in _topics(runs)
            }
            packers = [_RunPacker(robot, r, channels) for r in runs]
            first = min([int(r.t_ns[0]) for r in runs if r.t_ns.size] + [t0_ns])
            writer.add_message(
                channels["/robot_description"], first, string_message(robot.urdf_text), first
            )
            twist_ch = channels["/spacenav/twist"]
            twists = twist_layout().pack({"v": np.vstack([commands.twist, np.zeros((1, 6))])})
            add = writer.add_message
            for t_ns, src, k in _events(commands, runs, t0_ns):
                if src == 0:
                    add(twist_ch, t_ns, twists[k].tobytes(), t_ns)
                    continue
                for channel, data in packers[src - 1].messages(k):
                    add(channel, t_ns, data.tobytes(), t_ns)
            writer.finish()
        tmp.replace(path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path
