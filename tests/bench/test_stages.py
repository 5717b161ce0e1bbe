"""bench.stages: a simulate command's CPU by stage, the stages adding up to the command."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import pytest

from coordtool.bench.memory import cli_process
from coordtool.bench.stages import STAGES, StageClock, stage_split, stages_row
from coordtool.results.schema import LOG_FILE, METRICS_FILE, TIMESERIES_FILE


def _spin(seconds: float) -> None:
    end = time.process_time() + seconds
    while time.process_time() < end:
        pass


def test_nested_stages_are_charged_exclusively() -> None:
    clock = StageClock()
    outer = clock.wrap("outer", lambda: (_spin(0.02), inner()))
    inner = clock.wrap("inner", lambda: _spin(0.03))
    outer()
    seconds = clock.done()
    assert 0.02 <= seconds["outer"] < 0.03 + 0.02
    assert 0.03 <= seconds["inner"] < 0.03 + 0.02
    assert set(seconds) == {"other", "outer", "inner"}


def test_a_commands_stages_add_up_and_its_files_are_a_plain_runs(tmp_path: Path) -> None:
    split = stage_split(3.0, tmp_path / "staged", rounds=1)
    assert set(split.seconds) == set(STAGES)
    assert all(split.seconds[s] > 0 for s in ("imports", "loop", "metrics", "mcap", "parquet"))
    # the stages are the process's CPU: before its exit, the kernel's count and the clock's
    assert -0.02 < split.seconds["exit"] < 0.3 * split.total_s
    assert split.share["loop"] == pytest.approx(split.seconds["loop"] / split.total_s)
    label, value = stages_row(asdict(split))
    assert label == f"simulate 3 s, CPU by stage (of {split.total_s:.2f} s)"
    assert value.startswith("startup ") and value.count("%") == len(STAGES)
    cli_process(
        "simulate", "--scenario", "spaceball", "--duration", "3", "--out", str(tmp_path / "p")
    )
    for name in (METRICS_FILE, TIMESERIES_FILE, LOG_FILE):
        assert (tmp_path / "staged" / name).read_bytes() == (tmp_path / "p" / name).read_bytes()


def test_the_child_is_set_up_as_the_cli_before_it_imports_pyarrow(tmp_path: Path) -> None:
    # the command's Arrow pool is the system allocator (app.process.return_freed_memory);
    # the child's instrumenting imports pyarrow before the command's main() sets it up
    code = (
        "import sys; from coordtool.bench.stages import main; "
        "main(['--child', sys.argv[1], '--', '--help']); "
        "import pyarrow; print('pool', pyarrow.default_memory_pool().backend_name)"
    )
    env = {k: v for k, v in os.environ.items() if k != "ARROW_DEFAULT_MEMORY_POOL"}
    done = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "split.json")],
        capture_output=True, text=True, check=True, env=env,
    )  # fmt: skip
    assert done.stdout.splitlines()[-1] == "pool system"
    assert (tmp_path / "split.json").exists()


def test_the_split_from_the_command_line_leaves_no_files(tmp_path: Path) -> None:
    """`python -m coordtool.bench.stages` run from a folder writes its commands' results
    in a temp dir, not in that folder."""
    done = subprocess.run(
        [sys.executable, "-m", "coordtool.bench.stages", "--session", "2", "--rounds", "1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "total" in done.stdout
    assert list(tmp_path.iterdir()) == []


def test_the_split_into_a_given_folder_makes_no_temp_dir(tmp_path: Path) -> None:
    """With --out, the results go there and no temp dir is made (TMPDIR stays empty)."""
    temp, out = tmp_path / "temp", tmp_path / "out"
    temp.mkdir()
    done = subprocess.run(
        [sys.executable, "-m", "coordtool.bench.stages", "--session", "2", "--rounds", "1",
         "--out", str(out)],
        capture_output=True, text=True, check=False, env={**os.environ, "TMPDIR": str(temp)},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (out / "log.mcap").is_file()
    assert list(temp.iterdir()) == []
