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
from mcap.records import Schema
from mcap_ros2.writer import Writer

from coordtool.errors import BadResultError
from coordtool.logs.rosmsg import (
    WRITTEN_TYPES,
    Message,
    header,
    message_definition,
    pose,
    transform_stamped,
)

if TYPE_CHECKING:
    import pandas as pd

    from coordtool.commands import CommandStream
    from coordtool.kinematics import MobileManipulator

__all__ = ["WORLD_FRAME", "write_run_log"]

WORLD_FRAME = "world"
_NS = 1_000_000_000
_POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")
_ZERO_COV = [0.0] * 36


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


class _Messages:
    """Builds the messages of one controller at one step."""

    def __init__(self, robot: MobileManipulator, run: _ControllerRun) -> None:
        self.robot, self.run = robot, run
        self.prefix = f"{run.name}/"
        self.joint_names = [*robot.joint_names, *robot.wheel_joint_names]
        self.wheels = _wheel_positions(run.t_ns, run.u[:, :2])
        self.twist = _body_twist(run.t_ns, run.base)

    def at(self, k: int) -> Iterator[tuple[str, str, Message]]:
        """(topic, type, message) of step k."""
        run, ns, t = self.run, f"/{self.run.name}", int(self.run.t_ns[k])
        x, y, th = run.base[k]
        n = self.robot.n_joints
        yield (
            f"{ns}/joint_states",
            "sensor_msgs/msg/JointState",
            {
                "header": header(t, ""),
                "name": self.joint_names,
                "position": [*run.q[k], *self.wheels[k]],
                "velocity": [*run.u[k, 2 : 2 + n], *run.u[k, :2]],
                "effort": [],
            },
        )
        base_link = self.prefix + "base_link"
        yield (
            f"{ns}/odom",
            "nav_msgs/msg/Odometry",
            {
                "header": header(t, WORLD_FRAME),
                "child_frame_id": base_link,
                "pose": {"pose": pose((x, y, 0.0), (0.0, 0.0, th)), "covariance": _ZERO_COV},
                "twist": {
                    "twist": {
                        "linear": {"x": float(self.twist[k, 0]), "y": 0.0, "z": 0.0},
                        "angular": {"x": 0.0, "y": 0.0, "z": float(self.twist[k, 1])},
                    },
                    "covariance": _ZERO_COV,
                },
            },
        )
        for topic, row in (("ee_pose", run.ee[k]), ("ee_pose_desired", run.ee_d[k])):
            if np.all(np.isfinite(row)):  # a reference may be undefined before it starts
                yield (
                    f"{ns}/{topic}",
                    "geometry_msgs/msg/PoseStamped",
                    {"header": header(t, WORLD_FRAME), "pose": pose(row[:3], row[3:])},
                )
        yield "/tf", "tf2_msgs/msg/TFMessage", {"transforms": self._transforms(t, k)}

    def _transforms(self, t: int, k: int) -> list[Message]:
        """world -> base_link -> arm_base_link -> every arm link, all prefixed."""
        x, y, th = self.run.base[k]
        c, s = np.cos(th), np.sin(th)
        T_world_base = np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0], [0, 0, 0, 1.0]])
        p = self.prefix
        out = [
            transform_stamped(t, WORLD_FRAME, p + "base_link", T_world_base),
        ]
        links = self.robot.arm_link_poses(self.run.q[k])
        root = links[0][1] if links and links[0][0] == "arm_root" else "arm_base_link"
        out.append(transform_stamped(t, p + "base_link", p + root, self.robot.T_base_arm))
        out += [
            transform_stamped(t, p + parent, p + child, T_pc)
            for parent, child, T_pc in links
            if parent != "arm_root"  # the URDF root: placed by T_base_arm above
        ]
        return out


def _events(
    commands: CommandStream, runs: list[_ControllerRun], t0_ns: int
) -> Iterator[tuple[int, int, int]]:
    """(t_ns, source, index) in time order; source 0 is the command stream, i + 1 run i.

    The command stream has one more sample than commands.t_s: the zero twist at t_end_s.
    """
    cmd_t = t0_ns + np.round(np.append(commands.t_s, commands.t_end_s) * _NS).astype(np.int64)
    times = [cmd_t, *(r.t_ns for r in runs)]
    return heapq.merge(*(_stream(src, t_ns) for src, t_ns in enumerate(times)))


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
    builders = [_Messages(robot, r) for r in runs]
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("wb") as f:
            writer = Writer(f)
            schemas: dict[str, Schema] = {
                t: writer.register_msgdef(t, message_definition(t)) for t in WRITTEN_TYPES
            }
            first = min([int(r.t_ns[0]) for r in runs if r.t_ns.size] + [t0_ns])
            writer.write_message(
                "/robot_description",
                schemas["std_msgs/msg/String"],
                {"data": robot.urdf_text},
                log_time=first,
            )
            twist_schema = schemas["geometry_msgs/msg/Twist"]
            twists = np.vstack([commands.twist, np.zeros((1, 6))])
            for t_ns, src, k in _events(commands, runs, t0_ns):
                if src == 0:
                    v = [float(c) for c in twists[k]]
                    msg = {"linear": dict(zip("xyz", v[:3], strict=True))}
                    msg["angular"] = dict(zip("xyz", v[3:], strict=True))
                    writer.write_message("/spacenav/twist", twist_schema, msg, log_time=t_ns)
                    continue
                for topic, msgtype, message in builders[src - 1].at(k):
                    writer.write_message(topic, schemas[msgtype], message, log_time=t_ns)
            writer.finish()
        tmp.replace(path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path
