"""A replay streamed from the log's files writes the files of the replay of the whole Recording."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordtool.app import replay_job
from coordtool.app.replay_job import ReplayOptions, replay_to_dir
from coordtool.logs import row_files
from coordtool.replay import recorded
from coordtool.replay.inputs import CommandFrame
from coordtool.results.schema import LOG_FILE, METRICS_FILE, TIMESERIES_FILE
from tests.support.simlog import simulate_known_plant


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out, _ = simulate_known_plant(tmp_path_factory.mktemp("streamed"), duration_s=3.0)
    return out / LOG_FILE


def _files(out: Path) -> dict[str, bytes]:
    return {n: (out / n).read_bytes() for n in (METRICS_FILE, TIMESERIES_FILE, LOG_FILE)}


@pytest.mark.parametrize("frame", [CommandFrame.AUTO, CommandFrame.BASE])
def test_the_streamed_replay_writes_the_whole_ones_files(
    log: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, frame: CommandFrame
) -> None:
    # small blocks: the recorded entry reads many windows of the motion, each of many rows
    monkeypatch.setattr(recorded, "BLOCK_ROWS", 37)
    monkeypatch.setattr(row_files, "FILE_BLOCK_ROWS", 11)
    options = ReplayOptions(command_frame=frame)
    streamed = replay_to_dir(options, log, tmp_path / "streamed")
    chosen: list[bool] = []
    original = replay_job.needs_whole

    def whole(*args: object) -> bool:
        chosen.append(original(*args))  # type: ignore[arg-type]
        return True

    monkeypatch.setattr(replay_job, "needs_whole", whole)
    held = replay_to_dir(options, log, tmp_path / "whole")
    assert chosen == [False]  # the first replay streamed
    assert streamed.notes == held.notes
    assert _files(tmp_path / "streamed") == _files(tmp_path / "whole")
