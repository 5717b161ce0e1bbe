"""Typed time series read from robot logs: numpy arrays, never raw messages."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import numpy as np

__all__ = [
    "BasePoseSeries",
    "JointSeries",
    "LogFormat",
    "PoseSeries",
    "Recording",
    "TimeSource",
    "TwistSeries",
]


class LogFormat(StrEnum):
    """The container a log is stored in."""

    MCAP = "mcap"
    ROS1_BAG = "ros1-bag"
    ROS2_BAG = "ros2-bag"


class TimeSource(StrEnum):
    """Where a message's time comes from."""

    HEADER = "header"  # header stamp when non-zero, else the log time
    LOG = "log"  # always the time the recorder logged the message


@dataclass(frozen=True, slots=True)
class JointSeries:
    """Joint states of a fixed, ordered set of joints.

    Attributes:
        topic: log topic the samples come from.
        t_s: (N,) sample times [s] relative to Recording.t0_ns, non-decreasing.
        names: (n,) joint names, in the order of the columns.
        q: (N, n) joint positions [rad].
        qd: (N, n) joint velocities [rad/s]; NaN where the message carried none.
    """

    topic: str
    t_s: np.ndarray
    names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray


@dataclass(frozen=True, slots=True)
class BasePoseSeries:
    """Planar pose of the mobile base in a fixed frame.

    Attributes:
        topic: log topic the samples come from.
        frame_id: fixed frame the pose is expressed in (e.g. ``odom``, ``world``).
        child_frame_id: the base frame (e.g. ``base_link``).
        t_s: (N,) sample times [s] relative to Recording.t0_ns, non-decreasing.
        x_m: (N,) base x [m].
        y_m: (N,) base y [m].
        theta_rad: (N,) base heading [rad], unwrapped (continuous across +-pi).
        v_mps: (N,) forward speed in the base frame [m/s]; NaN when the source has none.
        omega_rad_s: (N,) yaw rate [rad/s]; NaN when the source has none.
    """

    topic: str
    frame_id: str
    child_frame_id: str
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    v_mps: np.ndarray
    omega_rad_s: np.ndarray


@dataclass(frozen=True, slots=True)
class TwistSeries:
    """Operator twists (the spaceball), as logged.

    Attributes:
        topic: log topic the samples come from.
        frame_id: header frame of the twists; empty when the message type has no header.
        t_s: (N,) sample times [s] relative to Recording.t0_ns, non-decreasing.
        twist: (N, 6) [vx, vy, vz, wx, wy, wz] (m/s, rad/s), in frame_id.
    """

    topic: str
    frame_id: str
    t_s: np.ndarray
    twist: np.ndarray


@dataclass(frozen=True, slots=True)
class PoseSeries:
    """Measured 6-D poses (e.g. of the end-effector).

    Attributes:
        topic: log topic the samples come from.
        frame_id: frame the poses are expressed in.
        t_s: (N,) sample times [s] relative to Recording.t0_ns, non-decreasing.
        T: (N, 4, 4) homogeneous poses T_frame_pose.
    """

    topic: str
    frame_id: str
    t_s: np.ndarray
    T: np.ndarray


@dataclass(frozen=True, slots=True)
class Recording:
    """What coordtool takes from one log.

    Attributes:
        path: the log file or bag folder.
        format: its container format.
        t0_ns: time [ns] that every series' t_s counts from (the earliest kept sample).
        commands: the operator's twists.
        arm: arm joint states, in the robot's joint order; None when the log has none.
        wheels: wheel joint states (left, right); None when the log has none.
        base: base pose from odometry or /tf; None when the log has none.
        ee_pose: measured end-effector pose; None when the log has none.
        notes: what was chosen and why (topics, frames), for the CLI to print.
    """

    path: Path
    format: LogFormat
    t0_ns: int
    commands: TwistSeries
    arm: JointSeries | None
    wheels: JointSeries | None
    base: BasePoseSeries | None
    ee_pose: PoseSeries | None
    notes: tuple[str, ...]
