"""write_result_dir: the three files of a run, streamed from its traces, all or nothing."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from mcap.reader import make_reader

from coordtool.errors import CoordtoolError
from coordtool.logs import ReadOptions, read_recording
from coordtool.results.directory import WRITERS, RunResult, run, write_result_dir
from coordtool.results.timeseries_writer import timeseries_frame
from coordtool.scenarios import build_inputs, load_scenario


@pytest.fixture(scope="module")
def result(robot) -> RunResult:
    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=4.0)
    return run(robot, scenario.plant, scenario.controller, inputs)


def test_files_hold_every_trace(tmp_path: Path, robot, result: RunResult) -> None:
    out = tmp_path / "run"
    write_result_dir(result, out)
    assert sorted(p.name for p in out.iterdir()) == sorted(WRITERS)
    frame = pd.read_parquet(out / "timeseries.parquet")
    pd.testing.assert_frame_equal(frame, timeseries_frame(result.traces))
    with (out / "log.mcap").open("rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    assert summary is not None and summary.statistics is not None
    counts = {
        summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()
    }
    for tr in result.traces:
        assert counts[f"/{tr.controller}/joint_states"] == tr.steps
    rec = read_recording(out / "log.mcap", ReadOptions.for_robot(robot))
    perceptive = next(tr for tr in result.traces if tr.controller == "perceptive")
    assert rec.arm is not None
    pd.testing.assert_frame_equal(pd.DataFrame(rec.arm.q), pd.DataFrame(perceptive.q))


def test_a_failing_writer_leaves_nothing(tmp_path: Path, result: RunResult) -> None:
    out = tmp_path / "run"
    writers = {**WRITERS, "no-such-folder/extra.json": WRITERS["metrics.json"]}
    with pytest.raises(CoordtoolError, match=r"run: cannot write results \(") as err:
        write_result_dir(result, out, writers)
    assert "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []
