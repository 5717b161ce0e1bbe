"""What a streamed run holds does not grow with a block or with the runs before the last.

The metrics take a block in pieces of ADD_ROWS rows (their temporaries, the arm's
Jacobians of every row among them, were a long run's peak), and a spilled run holds no
per-step array until the log is written (the earlier controllers' step times stayed in
memory while the last one ran).
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import coordtool.results.spill as spill_module
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import run_controller
from coordtool.core.metrics import MetricsAccumulator, TimeReferenceStream
from coordtool.core.metrics.accumulator import ADD_ROWS
from coordtool.core.trace import ControllerTrace
from coordtool.results.spill import READ_BYTES, SPILLED_FIELDS, TraceSpill
from coordtool.scenarios import build_inputs, load_scenario


def _rows(trace: ControllerTrace, a: int, b: int) -> ControllerTrace:
    """The rows a..b of a trace, as a sink gets a block (views)."""
    names = [n for n in ControllerTrace.__dataclass_fields__ if n not in ("controller", "tail_s")]
    return ControllerTrace(
        controller=trace.controller, tail_s=None, **{n: getattr(trace, n)[a:b] for n in names}
    )


@pytest.fixture(scope="module")
def long_trace(robot):
    """A perceptive run of several ADD_ROWS rows, with its inputs and settings."""
    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=60.0)
    trace = run_controller("perceptive", robot, scenario.plant, scenario.controller, inputs)
    assert trace.steps > 2.5 * ADD_ROWS
    return scenario, inputs, trace


def test_the_metrics_take_a_block_in_pieces(robot, long_trace, monkeypatch) -> None:
    scenario, inputs, trace = long_trace
    postures: list[int] = []
    reference_rows: list[int] = []
    manipulabilities = MobileManipulator.manipulabilities
    rows = TimeReferenceStream.rows

    def counted_postures(self, q):  # type: ignore[no-untyped-def]
        postures.append(q.shape[0])
        return manipulabilities(self, q)

    def counted_rows(self, a, b):  # type: ignore[no-untyped-def]
        reference_rows.append(b - a)
        return rows(self, a, b)

    monkeypatch.setattr(MobileManipulator, "manipulabilities", counted_postures)
    monkeypatch.setattr(TimeReferenceStream, "rows", counted_rows)
    acc = MetricsAccumulator(
        inputs.window_s, TimeReferenceStream(robot, scenario.controller, inputs), robot
    )
    acc.add(trace)  # one block of the whole run
    assert max(postures) <= ADD_ROWS and max(reference_rows) <= ADD_ROWS
    assert sum(reference_rows) == trace.steps == acc.steps
    assert len(reference_rows) == -(-trace.steps // ADD_ROWS)


def test_a_spilled_run_holds_no_step_until_it_is_read(tmp_path, long_trace) -> None:
    trace = long_trace[2]
    spill = TraceSpill(tmp_path, "run0")
    block = 1000
    tracemalloc.start()
    try:
        for a in range(0, trace.steps, block):
            spill.write(_rows(trace, a, a + block))
        run = spill.finish(trace.controller)
        held = tracemalloc.take_snapshot().filter_traces(
            [tracemalloc.Filter(True, spill_module.__file__)]
        )
        held_bytes = sum(stat.size for stat in held.statistics("filename"))
    finally:
        tracemalloc.stop()
    assert held_bytes < trace.steps  # a step's time alone is 8 bytes
    # read back: every field, whole and in windows that straddle the blocks written
    np.testing.assert_array_equal(run.t_s, trace.t_s)
    for lo, hi in ((0, 1), (999, 1001), (trace.steps - 7, trace.steps)):
        window = run.window(lo, hi)
        for name in SPILLED_FIELDS:
            np.testing.assert_array_equal(getattr(window, name), getattr(trace, name)[lo:hi])
    with pytest.raises(ValueError, match="window"):
        run.window(0, trace.steps + 1)


def test_a_spilled_run_is_read_ahead_within_read_bytes(tmp_path, long_trace, monkeypatch) -> None:
    """Windows read in order, as the log reads them, take few reads of each file; windows
    before the rows held have the run's rows too; no field holds more than READ_BYTES."""
    trace = long_trace[2]
    spill = TraceSpill(tmp_path, "run0")
    spill.write(trace)
    run = spill.finish(trace.controller)
    reads: list[str] = []
    read = spill_module._read

    def counted(path, width, lo, hi):  # type: ignore[no-untyped-def]
        reads.append(path.name)
        return read(path, width, lo, hi)

    def check(lo: int, hi: int) -> None:
        window = run.window(lo, hi)
        for name in SPILLED_FIELDS:
            np.testing.assert_array_equal(getattr(window, name), getattr(trace, name)[lo:hi])
            if name != "t_s":
                assert getattr(window, name).base.nbytes <= READ_BYTES

    monkeypatch.setattr(spill_module, "_read", counted)
    step, widest = 512, 8 * trace.u.shape[1]  # bytes a step of the widest field
    assert trace.steps * widest > 2 * READ_BYTES  # several spans
    in_order = [(a, min(a + step, trace.steps)) for a in range(0, trace.steps, step)]
    for lo, hi in in_order:
        check(lo, hi)
    spans = reads.count("run0.u.f8")
    assert spans <= -(-trace.steps * widest // (READ_BYTES - step * widest))
    assert len(in_order) > 2 * spans  # read ahead, not a read per window
    assert reads.count("run0.t_s.f8") == 1 and len(reads) == 1 + spans * 5
    for lo, hi in [(0, 3), (trace.steps - 3, trace.steps), (1, 2)]:  # back, then ahead
        check(lo, hi)
