"""bench.memory: writing's share of a run, and a coordtool process's wall, peak and CPU."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from coordtool.bench.memory import (
    child_process,
    cli_process,
    writing_share,
    writing_share_process,
)
from coordtool.results.schema import LOG_FILE


def test_writing_share_of_a_short_run(tmp_path: Path, robot) -> None:
    """Each round writes a new folder: what was there before is gone."""
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "before.txt").write_text("a file of the folder before")
    share = writing_share(robot, 3.0, tmp_path / "out")
    assert not (tmp_path / "out" / "before.txt").exists()
    writing = share.with_files_s - share.metrics_only_s
    assert share.share == pytest.approx(writing / share.with_files_s)
    assert share.steps >= 2 * 300  # both controllers, 100 Hz, 3 s and their tails
    assert share.writing_us_per_step == pytest.approx(writing / share.steps * 1e6)
    assert share.log_bytes == (tmp_path / "out" / LOG_FILE).stat().st_size > 0


def test_writing_share_in_a_process_set_up_as_the_cli(tmp_path: Path) -> None:
    share = writing_share_process(2.0, tmp_path / "out", rounds=1)
    assert share.session_s == 2.0 and share.steps >= 2 * 200
    assert share.with_files_s > share.metrics_only_s > 0
    assert share.log_bytes == (tmp_path / "out" / LOG_FILE).stat().st_size > 0


def test_a_process_has_its_cpu_time(tmp_path: Path) -> None:
    run = cli_process("simulate", "--duration", "1", "--out", str(tmp_path / "sim"))
    assert run.cpu_s > 0 and run.wall_s > 0 and run.peak_rss_mib > 50


def test_a_failed_child_names_itself_and_its_stderr() -> None:
    with pytest.raises(RuntimeError, match=r"the child failed: .*no such stage"):
        child_process([sys.executable, "-c", "import sys; sys.exit('no such stage')"], "the child")
