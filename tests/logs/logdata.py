"""A small run shaped like simulate's output, built from the real kinematics."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd
import pinocchio as pin

from coordtool.core.commands import CommandStream
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.trace import ControllerTrace
from coordtool.results.schema import POSE

CONTROLLERS = ("traditional", "perceptive")
SCALARS = ("e_pos", "e_yaw", "e_rot", "e_contour", "lag", "s_d", "s_star", "s_a", "s_b")


def make_commands(duration_s: float = 2.0, rate_hz: float = 50.0) -> CommandStream:
    """Operator twists from 0.1 s to duration - 0.2 s, at rate_hz."""
    t = np.arange(0.1, duration_s - 0.2, 1.0 / rate_hz)
    twist = np.zeros((t.size, 6))
    twist[:, 0] = 0.1
    twist[:, 5] = 0.05 * np.sin(t)
    return CommandStream(t_s=t, twist=twist, t_end_s=float(t[-1] + 1.0 / rate_hz))


def make_timeseries(
    robot: MobileManipulator, duration_s: float = 2.0, rate_hz: float = 100.0
) -> pd.DataFrame:
    """A DataFrame shaped like simulate's (docs/formats.md), from robot.fk of a made-up motion."""
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    n = robot.n_joints
    frames = []
    for c, name in enumerate(CONTROLLERS):
        u_l = 1.0 + 0.1 * c + 0.2 * np.sin(t)
        u_r = 1.1 + 0.1 * c + 0.2 * np.cos(t)
        v = robot.wheel_radius * (u_l + u_r) / 2
        w = robot.wheel_radius * (u_r - u_l) / robot.track_width
        theta = 0.3 + np.concatenate([[0.0], np.cumsum(w[:-1] / rate_hz)])
        x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(theta[:-1]) / rate_hz)])
        y = np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(theta[:-1]) / rate_hz)])
        q = robot.home + 0.2 * np.sin(np.outer(t, np.arange(1, n + 1)) * 0.5 + c)
        qd = 0.1 * np.cos(np.outer(t, np.arange(1, n + 1)) * 0.5 + c)
        ee = np.empty((t.size, 6))
        for k in range(t.size):
            T = robot.fk(np.array([x[k], y[k], theta[k]]), q[k])
            ee[k, :3], ee[k, 3:] = T[:3, 3], pin.rpy.matrixToRpy(T[:3, :3])
        ee_d = ee + 0.01
        cols: dict[str, object] = {"controller": name, "t": t}
        for i, key in enumerate(("x", "y", "z", "roll", "pitch", "yaw")):
            cols[key], cols[f"{key}_d"] = ee[:, i], ee_d[:, i]
        for key in ("e_pos", "e_yaw", "e_rot", "e_contour", "lag", "s_d"):
            cols[key] = np.full(t.size, 0.01)
        for key in ("s_star", "s_a", "s_b"):
            cols[key] = np.full(t.size, np.nan) if name == "traditional" else t * 0.1
        cols["u_l"], cols["u_r"] = u_l, u_r
        for i in range(n):
            cols[f"u_{i + 1}"] = qd[:, i]
        cols["base_x"], cols["base_y"], cols["base_theta"] = x, y, theta
        for i in range(n):
            cols[f"q_{i + 1}"] = q[:, i]
        cols["blocked_base"] = np.zeros(t.size, dtype=bool)
        cols["blocked_arm"] = np.zeros(t.size, dtype=bool)
        frames.append(pd.DataFrame(cols))
    return pd.concat(frames, ignore_index=True)


def traces_from_frame(frame: pd.DataFrame, n_joints: int) -> tuple[ControllerTrace, ...]:
    """The ControllerTraces whose timeseries_frame rows are frame's (progress zero, no tail)."""
    out = []
    joints = range(1, n_joints + 1)
    for name, df in frame.groupby("controller", sort=False):

        def cols(names: Iterable[str], df: pd.DataFrame = df) -> np.ndarray:
            return df[list(names)].to_numpy(float)

        out.append(
            ControllerTrace(
                controller=str(name),
                t_s=df["t"].to_numpy(float),
                pose=cols(POSE),
                pose_ref=cols(f"{c}_d" for c in POSE),
                **{k: df[k].to_numpy(float) for k in SCALARS},
                u=cols(["u_l", "u_r", *(f"u_{i}" for i in joints)]),
                base=cols(["base_x", "base_y", "base_theta"]),
                q=cols(f"q_{i}" for i in joints),
                blocked_base=df["blocked_base"].to_numpy(bool),
                blocked_arm=df["blocked_arm"].to_numpy(bool),
                progress=np.zeros(len(df)),
                tail_s=None,
            )
        )
    return tuple(out)
