"""Helpers of the sweep tests: small plans (2 s runs at 50 Hz), row comparisons, a worker killer."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Mapping
from pathlib import Path

import pandas as pd
import pyarrow as pa
from dask.distributed import Client

from coordtool.sweep import RunProgress, read_sweep_table
from coordtool.sweep.store import has_sweep_rows

_BUSY_TIMEOUT_S = 60.0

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


class WorkerKiller:
    """A sweep's ``on_run`` hook: once rows are stored, SIGKILL a worker that is running a task.

    Event-driven, not timed: it acts on the first finished run after rows are in the sweep
    directory, then waits for the scheduler to report a worker with a task in progress
    (there is one while runs remain), and kills that worker's process, as a machine lost.

    Attributes:
        killed: after the kill, the worker's address, its pid, the keys of the tasks it
            held and how many runs were done at that moment.
    """

    def __init__(self, client: Client, out_dir: Path, pids: Mapping[str, int]) -> None:
        self.client, self.out_dir, self.pids = client, Path(out_dir), dict(pids)
        self.killed: dict[str, object] = {}

    def __call__(self, progress: RunProgress) -> None:
        if self.killed or progress.done == progress.total or not has_sweep_rows(self.out_dir):
            return
        deadline = time.monotonic() + _BUSY_TIMEOUT_S
        while True:
            busy = {w: keys for w, keys in self.client.processing().items() if keys}
            if busy:
                break
            assert time.monotonic() < deadline, "no worker took a task while runs remained"
            time.sleep(0.01)
        worker, keys = sorted(busy.items())[0]
        os.kill(self.pids[worker], signal.SIGKILL)
        self.killed.update(worker=worker, pid=self.pids[worker], keys=set(keys),
                           done=progress.done)  # fmt: skip
