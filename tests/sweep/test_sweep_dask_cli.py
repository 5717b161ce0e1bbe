"""A real cluster: `dask scheduler` and two `dask worker` processes over TCP on the loopback,
as on separate machines; a sweep through --scheduler, then one that loses a worker."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pytest
from dask.distributed import Client

from coordtool.sweep import (
    ClusterOptions,
    SweepOptions,
    expand,
    load_plan,
    rows_to_table,
    run_one,
    sweep_to_dir,
)
from tests.support.cli import assert_one_line_error, run_cli
from tests.sweep.sweep_helpers import (
    BAD_Q_SCENARIO,
    WorkerKiller,
    frame_without_timing,
    sweep_frame,
)

pytestmark = pytest.mark.slow  # a dask-CLI cluster that loses a worker

BIN = Path(sys.executable).parent
# The compensated controller's step is Python (the others' are compiled: a run of theirs
# takes about a millisecond), so runs last long enough for tasks to be in progress when
# the first rows are stored: WorkerKiller's premise. Without it the whole sweep could end
# on the workers before the client saw its first row.
PLAN = """
scenario = ["straight-line", "bad-q.toml"]
controllers = ["traditional", "perceptive", "compensated"]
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


@contextmanager
def _dask_cli_cluster(
    tmp_path: Path, wrappers: Sequence[Sequence[str]]
) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """(scheduler address, the worker processes): each its own process, as the dask CLI
    starts them on separate machines; workers without a nanny, so a killed one stays dead.
    Worker i's command line starts with ``wrappers[i]`` (e.g. another mount namespace)."""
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
                    *wrapper,
                    str(BIN / "dask"),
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
            for i, wrapper in enumerate(wrappers)
        ]
        procs += workers
        with Client(address, timeout=_START_TIMEOUT_S) as client:
            client.wait_for_workers(len(workers), timeout=_START_TIMEOUT_S)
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


@pytest.fixture
def dask_cli_cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A scheduler and two plain workers."""
    with _dask_cli_cluster(tmp_path, [[], []]) as cluster:
        yield cluster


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
    assert_one_line_error(proc, "6 of 12 runs failed")  # exit 1: not every run finished
    assert "12 runs: 0 already done, 12 run, 6 failed" in proc.stdout
    pd.testing.assert_frame_equal(sweep_frame(out), expected, check_exact=True)

    # the same sweep again; a busy worker is killed (SIGKILL, as a machine lost) once the
    # first rows are stored
    by_pid = {w.pid: w for w in workers}
    again = tmp_path / "again"
    with Client(address) as client:
        killer = WorkerKiller(client, again, client.run(os.getpid))
        options = ClusterOptions(scheduler=address, flush_s=0.0)
        outcome = sweep_to_dir(SweepOptions(plan, again, options), on_run=killer)
    assert killer.killed, "the sweep ended before a worker could be killed"
    assert 0 < killer.killed["done"] < len(specs)  # type: ignore[operator]
    assert by_pid[killer.killed["pid"]].wait(timeout=10) == -signal.SIGKILL  # type: ignore[index]
    assert (outcome.runs, outcome.ran, outcome.failed) == (12, 12, 6)
    frame = sweep_frame(again)
    assert not frame.duplicated(["run_id", "controller"]).any()
    pd.testing.assert_frame_equal(frame, expected, check_exact=True)


def test_worker_without_the_sweeps_files_is_one_error_line(tmp_path: Path):
    """A worker that does not see the client's files (here: its own mount namespace, with an
    empty file system over the plan's folder, as a machine without the shared disk): the
    sweep stops before anything runs, with one line naming that worker and the file."""
    data = tmp_path / "data"
    data.mkdir()
    (data / "mine.toml").write_text('name = "mine"\n[commands]\nkind = "constant"\n'
                                    "twist = [0.0, 0.05, 0.0, 0.0, 0.0, 0.0]\n")  # fmt: skip
    plan = data / "SWEEP.toml"
    plan.write_text('scenario = "mine.toml"\n[fixed]\nduration_s = 1.0\n[grid]\nseed = [0, 1]\n')
    blind = ["unshare", "--user", "--map-root-user", "--mount", "sh", "-c",
             f'mount -t tmpfs tmpfs "{data}" && exec "$0" "$@"']  # fmt: skip
    with _dask_cli_cluster(tmp_path, [[], blind]) as (address, _):
        with Client(address) as client:
            seen = client.run(os.path.exists, str(data / "mine.toml"))
            names = {w: info["name"] for w, info in client.scheduler_info()["workers"].items()}
        assert {names[w]: ok for w, ok in seen.items()} == {"w0": True, "w1": False}
        hidden = next(w for w, name in names.items() if name == "w1")
        out = tmp_path / "out"
        proc = run_cli("sweep", plan, "--out", out, "--scheduler", address)
    assert proc.returncode == 1
    assert proc.stderr.splitlines() == [
        f"error: worker {hidden}: cannot read {data / 'mine.toml'}; every worker needs the "
        "sweep's robot, scenario and log files at the same path (e.g. a shared file system), "
        "see docs/sweep.md"
    ]
    assert not out.exists()
