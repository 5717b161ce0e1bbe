"""A replay's folder of log rows: beside --out, and removed by the next run if it is killed."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest

from tests.support.cli import run_cli, start_cli


@pytest.fixture(scope="module")
def long_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 10-minute session: its replay runs for seconds after the log is read."""
    out = tmp_path_factory.mktemp("long") / "sim"
    done = run_cli("simulate", "--scenario", "spaceball", "--duration", "600", "--out", out)
    assert done.returncode == 0, done.stderr
    return out / "log.mcap"


def _rows_folders(parent: Path, name: str) -> list[Path]:
    """The hidden siblings of parent/name that hold a log's rows (streamed.open_recording)."""
    return [d for d in parent.glob(f".{name}.*.tmp") if (d / "arm.final").is_file()]


def test_a_killed_replays_rows_folder_is_beside_out_and_the_next_run_removes_it(
    tmp_path: Path, long_log: Path
) -> None:
    results, system_tmp = tmp_path / "results", tmp_path / "tmp"
    system_tmp.mkdir()
    out = results / "replay"
    env = {"TMPDIR": str(system_tmp)}  # where the rows went before
    proc = start_cli("replay", long_log, "--out", out, "--seed", "1", env=env)
    end = time.monotonic() + 120
    while not _rows_folders(results, "replay"):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "no rows folder beside --out"
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    (left,) = _rows_folders(results, "replay")  # the test's premise: SIGKILL cleans nothing
    assert f".replay.{proc.pid}." in left.name
    assert list(system_tmp.iterdir()) == []

    again = run_cli("replay", long_log, "--out", out, "--seed", "2", env=env)
    assert again.returncode == 0, again.stderr
    assert not left.exists()  # the dead replay's rows, removed by this run's lock of --out
    assert sorted(p.name for p in results.iterdir()) == ["replay"]  # its own rows gone too
    assert list(system_tmp.iterdir()) == []
    assert json.loads((out / "metrics.json").read_text())["seed"] == 2
