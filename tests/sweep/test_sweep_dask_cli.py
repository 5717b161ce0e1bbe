"""A real cluster: `dask scheduler` and two `dask worker` processes over TCP on the loopback,
as on separate machines; a sweep through --scheduler, then one that loses a worker."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
from dask.distributed import Client

from coordtool.sweep import (
    ClusterOptions,
    RunProgress,
    SweepOptions,
    expand,
    load_plan,
    rows_to_table,
    run_one,
    sweep_to_dir,
)
from tests.support.cli import run_cli
from tests.sweep.sweep_helpers import BAD_Q_SCENARIO, frame_without_timing, sweep_frame

pytestmark = pytest.mark.slow  # a dask-CLI cluster that loses a worker

BIN = Path(sys.executable).parent
PLAN = """
scenario = ["straight-line", "bad-q.toml"]
[fixed]
duration_s = 6.0
rate_hz = 50.0
[grid]
seed = [0, 1, 2, 3, 4, 5]
"""
_START_TIMEOUT_S = 60.0


def _wait_for_file(path: Path, proc: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + _START_TIMEOUT_S
    while not path.is_file():
        assert proc.poll() is None, "dask scheduler exited"
        assert time.monotonic() < deadline, "dask scheduler did not start"
        time.sleep(0.05)


@pytest.fixture
def dask_cli_cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """(scheduler address, the two worker processes): each its own process, as the dask CLI
    starts them on separate machines; workers without a nanny, so a killed one stays dead."""
    scheduler_file = tmp_path / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(subprocess.Popen([BIN / "dask", "scheduler", "--host", "127.0.0.1",
                                       "--port", "0", "--no-dashboard",
                                       "--scheduler-file", scheduler_file], **quiet))  # fmt: skip
        _wait_for_file(scheduler_file, procs[0])
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = [
            subprocess.Popen(
                [
                    BIN / "dask",
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                    "--name",
                    f"w{i}",
                ],
                **quiet,
            )
            for i in range(2)
        ]
        procs += workers
        with Client(address, timeout=_START_TIMEOUT_S) as client:
            client.wait_for_workers(2, timeout=_START_TIMEOUT_S)
        yield address, workers
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def test_dask_cli_cluster_loses_a_worker(
    dask_cli_cluster: tuple[str, list[subprocess.Popen[bytes]]], tmp_path: Path
):
    address, workers = dask_cli_cluster
    (tmp_path / "bad-q.toml").write_text(BAD_Q_SCENARIO)
    plan = tmp_path / "SWEEP.toml"
    plan.write_text(PLAN)
    specs = expand(load_plan(plan))
    expected = frame_without_timing(rows_to_table([r for s in specs for r in run_one(s)]))

    # the command line, as a user on another machine would run it
    out = tmp_path / "cli"
    proc = run_cli("sweep", plan, "--out", out, "--scheduler", address)
    assert proc.returncode == 0, proc.stderr
    assert "12 runs: 0 already done, 12 run, 6 failed" in proc.stdout
    pd.testing.assert_frame_equal(sweep_frame(out), expected, check_exact=True)

    # the same sweep again; a worker is killed (SIGKILL, as a machine lost) mid-sweep
    by_pid = {w.pid: w for w in workers}
    with Client(address) as client:
        pids = client.run(os.getpid)
        killed: list[int] = []

        def kill_busy_worker(progress: RunProgress) -> None:
            if killed or progress.done == progress.total:
                return
            busy = [addr for addr, keys in client.processing().items() if keys]
            if busy:
                pid = pids[busy[0]]
                os.kill(by_pid[pid].pid, signal.SIGKILL)
                killed.append(pid)

        again = tmp_path / "again"
        outcome = sweep_to_dir(SweepOptions(plan, again, ClusterOptions(scheduler=address)),
                               on_run=kill_busy_worker)  # fmt: skip
    assert killed, "no worker was busy after the first runs"
    assert by_pid[killed[0]].wait(timeout=10) == -signal.SIGKILL
    assert (outcome.runs, outcome.ran, outcome.failed) == (12, 12, 6)
    frame = sweep_frame(again)
    assert not frame.duplicated(["run_id", "controller"]).any()
    pd.testing.assert_frame_equal(frame, expected, check_exact=True)
