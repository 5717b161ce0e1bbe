"""Helpers of the sweep tests: small plans (2 s runs at 50 Hz) and row comparisons."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow as pa

from coordtool.sweep import read_sweep_table

SMALL_PLAN = """
scenario = ["straight-line", "bad-q.toml"]
[fixed]
duration_s = 2.0
rate_hz = 50.0
block_length_s = 0.5
[grid]
tau_b_s = [0.3, 0.9]
seed = [0, 1]
[random]
draws = 2
draw_seed = 5
block_start_s = { low = 0.5, high = 1.2 }
"""

# Loads fine, fails when its inputs are built (3 joints for a 7-joint robot): a run that
# fails on the worker, to check failed runs are recorded with their error.
BAD_Q_SCENARIO = """
name = "bad-q"
[commands]
kind = "constant"
twist = [0.0, 0.08, 0.0, 0.0, 0.0, 0.0]
[initial]
q = [0.0, 0.5, 0.0]
"""


def frame_without_timing(table: pa.Table) -> pd.DataFrame:
    """A sweep table as a DataFrame sorted by run and controller, wall-clock column dropped."""
    df = table.to_pandas()
    df = df.drop(columns=["wall_s"]).sort_values(["run_index", "controller"], na_position="last")
    return df.reset_index(drop=True)


def sweep_frame(out_dir: Path) -> pd.DataFrame:
    """The rows of a sweep directory, as ``frame_without_timing``."""
    return frame_without_timing(read_sweep_table(out_dir))
