"""Helpers for the report tests: run the real simulate, write synthetic result dirs."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from tests.support.cli import start_cli


def coordtool(command: str, out: Path, *args: str) -> Path:
    """Run the real ``coordtool COMMAND ARGS --out OUT`` and return ``out``."""
    return coordtool_all([(command, out, *args)])[0]


def coordtool_all(jobs: list[tuple[str, Path, *tuple[str, ...]]]) -> list[Path]:
    """Run several ``coordtool COMMAND --out OUT ARGS`` at once; return their OUTs."""
    procs = [(job, start_cli(job[0], *job[2:], "--out", job[1])) for job in jobs]
    for job, proc in procs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"coordtool {job} failed:\n{err}"
    return [out for _, out, *_ in jobs]


def controller_frame(name: str, duration_s: float, rate_hz: float, seed: int) -> pd.DataFrame:
    """Plausible rows of one controller: a line along y, the base blocked for a while."""
    rng = np.random.default_rng(seed)
    n = round(duration_s * rate_hz) + 1
    t = np.arange(n) / rate_hz
    perceptive = name == "perceptive"
    blocked = (t >= 0.4 * duration_s) & (t < 0.55 * duration_s)
    scale = 0.3 if perceptive else 1.0
    e_pos = np.abs(scale * 0.02 * (1 + np.sin(t)) + 0.002 * rng.standard_normal(n))
    e_pos[blocked] *= 1.0 if perceptive else 4.0
    e_yaw = scale * 0.05 * np.sin(0.7 * t) + 0.003 * rng.standard_normal(n)
    s_d = 0.1 * t
    unused = np.full(n, np.nan)
    zeros = np.zeros(n)
    data: dict[str, object] = {
        "controller": [name] * n,
        "t": t,
        **{"x": 1.0 + 0.5 * e_pos, "y": s_d - e_pos, "z": zeros + 0.8},
        **{"roll": zeros, "pitch": zeros, "yaw": e_yaw},
        **{"x_d": zeros + 1.0, "y_d": s_d, "z_d": zeros + 0.8},
        **{"roll_d": zeros, "pitch_d": zeros, "yaw_d": zeros},
        **{"e_pos": e_pos, "e_yaw": e_yaw, "e_rot": 1.1 * np.abs(e_yaw)},
        **{"e_contour": 0.7 * e_pos, "lag": e_pos / 0.1, "s_d": s_d},
        "s_star": s_d - e_pos if perceptive else unused,
        "s_a": s_d - 0.5 * e_pos if perceptive else unused,
        "s_b": s_d - e_pos if perceptive else unused,
        "u_l": 1.0 + 0.1 * rng.standard_normal(n),
        "u_r": 1.2 + 0.1 * rng.standard_normal(n),
        **{f"u_{i}": 0.3 * np.sin(t * i / 3) + 0.01 * rng.standard_normal(n) for i in range(1, 8)},
        **{"base_x": zeros, "base_y": 0.9 * s_d, "base_theta": zeros},
        **{f"q_{i}": zeros for i in range(1, 8)},
        "blocked_base": blocked,
        "blocked_arm": np.zeros(n, dtype=bool),
    }
    return pd.DataFrame(data)


def metrics_doc(frames: dict[str, pd.DataFrame], duration_s: float, rate_hz: float) -> dict:
    """A metrics.json document consistent with the frames."""
    controllers = {}
    for name, df in frames.items():
        u_joint = df[[f"u_{i}" for i in range(1, 8)]].abs().to_numpy()
        controllers[name] = {
            "pos_rms_m": float(np.sqrt(np.mean(df.e_pos**2))),
            "pos_max_m": float(df.e_pos.max()),
            "yaw_rms_rad": float(np.sqrt(np.mean(df.e_yaw**2))),
            "yaw_max_rad": float(df.e_yaw.abs().max()),
            "rot_rms_rad": float(np.sqrt(np.mean(df.e_rot**2))),
            "rot_max_rad": float(df.e_rot.max()),
            "contour_rms_m": float(np.sqrt(np.mean(df.e_contour**2))),
            "contour_max_m": float(df.e_contour.max()),
            "lag_max_s": float(df.lag.max()),
            "cmd_wheel_peak_rad_s": float(df[["u_l", "u_r"]].abs().to_numpy().max()),
            "cmd_joint_peak_rad_s": float(u_joint.max()),
            "limit_time_s": 0.0 if name == "perceptive" else 0.25 * duration_s,
            "manipulability_min": 0.05,
            "path_completed": 1.0 if name == "perceptive" else 0.97,
            "tail_s": 0.0,
            "steps": len(df),
        }
    return {
        "schema": "coordtool.metrics/1",
        "scenario": "synthetic",
        "source": "recorded.mcap" if "recorded" in frames else "synthetic",
        "source_sha256": "ab" * 32 if "recorded" in frames else None,
        "coordtool_version": "0.1.0",
        "duration_s": duration_s,
        "window_s": [0.0, duration_s],
        "events": [{"target": "base", "start": 0.4 * duration_s, "end": 0.55 * duration_s}],
        "seed": 0,
        "rate_hz": rate_hz,
        "robot": {
            "name": "msu",
            "wheel_speed_limit_rad_s": 8.0,
            "joint_velocity_limit_rad_s": [2.0] * 7,
        },
        "plant": {"tau_base_s": 0.5, "turning_efficiency": 0.8},
        "controller_settings": {"k_r": 2.0, "k_b": 1.5, "k_a": 4.0},
        "controllers": controllers,
    }


def write_result_dir(
    out: Path,
    *,
    duration_s: float = 4.0,
    rate_hz: float = 50.0,
    controllers: tuple[str, ...] = ("traditional", "perceptive"),
    edit: Callable[[dict[str, pd.DataFrame]], None] | None = None,
) -> Path:
    """Write metrics.json and timeseries.parquet of a synthetic run into ``out``.

    Args:
        out: the result directory (created).
        duration_s: run length.
        rate_hz: rows per second per controller.
        controllers: controller names.
        edit: called with the frames after metrics are computed, to corrupt them.
    """
    out.mkdir(parents=True, exist_ok=True)
    frames = {
        name: controller_frame(name, duration_s, rate_hz, seed=i)
        for i, name in enumerate(controllers)
    }
    doc = metrics_doc(frames, duration_s, rate_hz)
    if edit is not None:
        edit(frames)
    (out / "metrics.json").write_text(json.dumps(doc, indent=2))
    pd.concat(frames.values(), ignore_index=True).to_parquet(out / "timeseries.parquet")
    return out
