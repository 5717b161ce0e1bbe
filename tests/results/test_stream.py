"""run_to_dir: the files of a run streamed block by block equal those of the traces held whole."""

from __future__ import annotations

import json
import subprocess
import sys
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.core.loop import run_controller, stream_controller
from coordtool.core.metrics import (
    MetricsAccumulator,
    TimeReferenceStream,
    controller_metrics,
    time_reference,
)
from coordtool.core.trace import ControllerTrace
from coordtool.logs import ReadOptions, read_recording
from coordtool.replay.inputs import ReplaySettings, replay_inputs
from coordtool.replay.recorded import stream_recorded
from coordtool.results.directory import WRITERS, RunResult, run, write_result_dir
from coordtool.results.schema import LOG_FILE, METRICS_FILE, TIMESERIES_FILE
from coordtool.results.stream import run_to_dir
from coordtool.results.timeseries_writer import write_timeseries
from coordtool.scenarios import build_inputs, load_scenario

SAMPLE_LOG = Path(__file__).parents[2] / "sample_logs" / "spaceball.mcap"
FILES = (METRICS_FILE, TIMESERIES_FILE, LOG_FILE)


class _Blocks:
    """A TraceSink keeping a copy of every block."""

    def __init__(self) -> None:
        self.blocks: list[ControllerTrace] = []

    def write(self, block: ControllerTrace) -> None:
        fields = {
            name: getattr(block, name).copy()
            for name in ControllerTrace.__dataclass_fields__
            if name not in ("controller", "tail_s")
        }
        self.blocks.append(ControllerTrace(controller=block.controller, tail_s=None, **fields))


def _concat(blocks: list[ControllerTrace]) -> dict[str, np.ndarray]:
    names = [n for n in ControllerTrace.__dataclass_fields__ if n not in ("controller", "tail_s")]
    return {n: np.concatenate([getattr(b, n) for b in blocks]) for n in names}


def _whole_dir(result: RunResult, out: Path, rows: int) -> None:
    """write_result_dir with timeseries.parquet's row groups of `rows` rows."""
    writers = {
        **WRITERS,
        TIMESERIES_FILE: lambda r, path: write_timeseries(path, r.traces, rows),
    }
    write_result_dir(result, out, writers)


def _same_files(a: Path, b: Path) -> None:
    assert sorted(p.name for p in a.iterdir()) == sorted(FILES)
    assert sorted(p.name for p in b.iterdir()) == sorted(FILES)
    for name in FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.fixture(scope="module")
def spaceball(robot):
    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=9.0)
    return scenario, inputs


def test_streamed_rows_are_the_whole_trace(robot, spaceball) -> None:
    """The sink gets blocks of at most block_rows rows that make up run_controller's trace."""
    scenario, inputs = spaceball
    for name in ("traditional", "perceptive"):
        whole = run_controller(name, robot, scenario.plant, scenario.controller, inputs)
        sink = _Blocks()
        streamed = stream_controller(
            name, robot, scenario.plant, scenario.controller, inputs, sink, block_rows=137
        )
        assert [b.steps for b in sink.blocks[:-1]] == [137] * (len(sink.blocks) - 1)
        assert 0 < sink.blocks[-1].steps <= 137
        assert streamed.steps == whole.steps > 3 * 137
        assert streamed.tail_s == whole.tail_s
        assert streamed.t_last_s == whole.t_s[-1]
        for field, values in _concat(sink.blocks).items():
            np.testing.assert_array_equal(values, getattr(whole, field), err_msg=field)


@pytest.mark.parametrize("rows", [1, 61, 500, 100_000])
def test_metrics_do_not_depend_on_the_blocks(robot, spaceball, rows) -> None:
    scenario, inputs = spaceball
    trace = run_controller("perceptive", robot, scenario.plant, scenario.controller, inputs)
    reference = time_reference(robot, scenario.controller, inputs, trace.steps)
    whole = controller_metrics(trace, inputs.window_s, reference, robot)
    sink = _Blocks()
    stream_controller(
        "perceptive", robot, scenario.plant, scenario.controller, inputs, sink, block_rows=rows
    )
    acc = MetricsAccumulator(
        inputs.window_s, TimeReferenceStream(robot, scenario.controller, inputs), robot
    )
    for block in sink.blocks:
        acc.add(block)
    assert acc.result(trace.tail_s).to_json() == whole.to_json()


def test_metrics_against_numpy_over_the_window(robot, spaceball) -> None:
    """Independent of the accumulator: numpy's mean and max over the window's rows."""
    scenario, inputs = spaceball
    trace = run_controller("traditional", robot, scenario.plant, scenario.controller, inputs)
    m = controller_metrics(trace, inputs.window_s)
    t0, t1 = inputs.window_s
    w = (trace.t_s >= t0 - 1e-9) & (trace.t_s <= t1 + 1e-9)
    assert w.sum() < trace.steps  # the tail is left out
    assert m.pos_rms_m == pytest.approx(np.sqrt(np.mean(trace.e_pos[w] ** 2)), rel=1e-13)
    assert m.contour_rms_m == pytest.approx(np.sqrt(np.mean(trace.e_contour[w] ** 2)), rel=1e-13)
    assert m.rot_max_rad == np.max(np.abs(trace.e_rot[w]))
    assert m.lag_max_s == np.max(np.abs(trace.lag[w]))
    assert m.cmd_wheel_peak_rad_s == np.max(np.abs(trace.u[:, :2]))


@pytest.mark.parametrize("controllers", [DEFAULT_CONTROLLERS, ("compensated", "traditional")])
def test_streamed_simulation_files_equal_the_whole_ones(
    tmp_path, robot, spaceball, controllers
) -> None:
    """Blocks of 300 rows (row groups of 300, MCAP windows of 256 across them)."""
    scenario, inputs = spaceball
    result = run(robot, scenario.plant, scenario.controller, inputs, controllers=controllers)
    _whole_dir(result, tmp_path / "whole", 300)
    summary = run_to_dir(
        robot, scenario.plant, scenario.controller, inputs, tmp_path / "streamed",
        controllers=controllers, block_rows=300,
    )  # fmt: skip
    _same_files(tmp_path / "whole", tmp_path / "streamed")
    assert dict(summary.metrics) == dict(result.metrics)
    assert dict(summary.references) == dict(result.references)
    assert summary.duration_s == result.duration_s
    assert sorted(p.name for p in tmp_path.iterdir()) == ["streamed", "whole"]  # no spill left


def test_streamed_files_with_the_default_blocks(tmp_path, robot, spaceball) -> None:
    scenario, inputs = spaceball
    write_result_dir(run(robot, scenario.plant, scenario.controller, inputs), tmp_path / "whole")
    run_to_dir(robot, scenario.plant, scenario.controller, inputs, tmp_path / "streamed")
    _same_files(tmp_path / "whole", tmp_path / "streamed")


def test_streamed_replay_files_equal_the_whole_ones(tmp_path, robot) -> None:
    """A replay of the sample log: the recorded entry streamed too (blocks of 211 rows)."""
    recording = read_recording(SAMPLE_LOG, ReadOptions.for_robot(robot))
    scenario = load_scenario("spaceball")
    plant, control = scenario.plant, scenario.controller
    replay = replay_inputs(recording, robot, ReplaySettings(), ())
    assert replay.motion is not None
    result = run(robot, plant, control, replay.inputs, recorded=replay.recorded(robot, control))
    _whole_dir(result, tmp_path / "whole", 211)
    recorded = partial(
        stream_recorded, robot, control, replay.inputs, replay.motion, block_rows=211
    )
    summary = run_to_dir(
        robot, plant, control, replay.inputs, tmp_path / "streamed", recorded=recorded,
        block_rows=211,
    )  # fmt: skip
    _same_files(tmp_path / "whole", tmp_path / "streamed")
    assert list(summary.metrics) == ["traditional", "perceptive", "recorded"]
    doc = json.loads((tmp_path / "streamed" / METRICS_FILE).read_text())
    assert doc["controllers"]["recorded"]["steps"] == result.traces[-1].steps > 211


def test_a_simulation_does_not_import_pandas(tmp_path) -> None:
    """pandas (~35 MB resident) is for reading results back, not for writing them."""
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from coordtool.app.jobs import SimulateOptions, simulate_to_dir\n"
        f"simulate_to_dir(SimulateOptions(duration_s=1.0), Path({str(tmp_path / 'o')!r}))\n"
        "assert 'pandas' not in sys.modules, 'pandas imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
    assert (tmp_path / "o" / TIMESERIES_FILE).is_file()
