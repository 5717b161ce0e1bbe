"""The local workers' server: a fork of the client when it runs one thread, else the stdlib's;
Ctrl-C at the terminal stops the sweep, not the server or its workers, and none outlives it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coordtool.sweep import read_sweep_table
from coordtool.sweep.store import has_sweep_rows
from tests.support.cli import COORDTOOL, _env

pytestmark = pytest.mark.slow  # local clusters in processes of their own

SCRIPT = """
import json, os, select, sys, threading
from dask.distributed import Client
from coordtool.sweep.engine import local_cluster
from coordtool.sweep.forkserver import start_worker_server
from multiprocessing import forkserver

if sys.argv[1] == "thread":  # e.g. a progress bar's: no fork then
    threading.Thread(target=threading.Event().wait, daemon=True).start()
r, w = os.pipe()  # e.g. a pipe to a subprocess of the caller: the server must not hold it
how = [start_worker_server()]
os.close(w)
released = select.select([r], [], [], 10)[0] == [r] and os.read(r, 1) == b""
with local_cluster(2) as cluster, Client(cluster) as client:
    how.append(start_worker_server())
    parents = sorted(set(client.run(os.getppid).values()))
    ok = client.run(lambda: __import__("signal").getsignal(2) == __import__("signal").SIG_IGN)
server = forkserver._forkserver._forkserver_pid
cmdline = lambda pid: open(f"/proc/{pid}/cmdline").read()
print(json.dumps({"how": how, "server": server, "parents": parents, "released": released,
                  "ignore_ctrl_c": list(ok.values()),
                  "same_cmdline": cmdline(server) == cmdline(os.getpid())}))
"""


def _gone(pid: int, timeout_s: float = 20.0) -> bool:
    """Whether the process has exited (and been reaped) within the timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except FileNotFoundError:
            return True
        if state == "Z":
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize(("threads", "how"), [("one", "forked"), ("thread", "executed")])
def test_workers_fork_from_a_copy_of_the_client_when_it_runs_one_thread(threads: str, how: str):
    proc = subprocess.run([sys.executable, "-c", SCRIPT, threads], capture_output=True,
                          text=True, timeout=300, env=_env(None), check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout.splitlines()[-1])
    assert got["how"] == [how, "running"]  # every later cluster uses the same server
    assert got["parents"] == [got["server"]]  # both workers forked from it
    assert got["same_cmdline"] is (how == "forked")  # a copy, not a new interpreter
    assert got["ignore_ctrl_c"] == [True, True]
    assert got["released"]  # the caller's pipe reached its end: the server holds no copy
    assert _gone(got["server"]), "the workers' server outlived the client"


# 200 runs of about 0.1 s of CPU each: the first rows are stored after 2 s (flush_s), long
# before the last run, however fast the machine
PLAN = """
scenario = "spaceball"
[fixed]
duration_s = 60.0
[grid]
seed = { start = 0, stop = 199, num = 200 }
"""


def test_ctrl_c_stops_the_sweep_keeps_its_rows_and_leaves_no_process(tmp_path: Path):
    """SIGINT to the command's whole process group, as a terminal's Ctrl-C: the command says
    where the finished runs are and exits 130; the server and workers (same group) ignore
    it and are gone once the command has ended."""
    plan, out = tmp_path / "SWEEP.toml", tmp_path / "out"
    plan.write_text(PLAN)
    proc = subprocess.Popen([str(COORDTOOL), "sweep", str(plan), "--out", str(out),
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=_env(None), start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not has_sweep_rows(out):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no rows were stored"
            time.sleep(0.05)
        group = [int(p) for p in os.listdir("/proc") if p.isdigit() and _in_group(int(p), proc.pid)]
        assert len(group) >= 4  # the command, its server, two workers
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr
    assert stderr.splitlines() == [
        f"error: interrupted; finished runs are in {out}/sweep.parquet, --resume continues"
    ]
    assert stdout == ""
    assert 0 < read_sweep_table(out).num_rows < 400  # 200 runs, 2 controllers
    assert all(_gone(pid) for pid in group if pid != proc.pid)


def _in_group(pid: int, pgid: int) -> bool:
    try:
        return os.getpgid(pid) == pgid
    except OSError:
        return False
