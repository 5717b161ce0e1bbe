"""A run streamed into its result directory while it runs: memory bounded by a block of rows."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import MappingProxyType

from coordtool.atomic import atomic_dir, temp_sibling
from coordtool.core.control import (
    DEFAULT_CONTROLLERS,
    RECORDED,
    NamedController,
    TraditionalController,
    named,
)
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs, stream_controller
from coordtool.core.metrics import ControllerMetrics, MetricsAccumulator, TimeReferenceStream
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.trace import BLOCK_ROWS, ControllerTrace, StreamedRun, TraceSink
from coordtool.errors import CoordtoolError
from coordtool.logs.mcap_writer import DEFAULT_TF_RATE_HZ, write_trace_log
from coordtool.results.metrics_file import write_metrics
from coordtool.results.schema import LOG_FILE, METRICS_FILE, TIMESERIES_FILE
from coordtool.results.spill import SpilledRun, TraceSpill
from coordtool.results.timeseries_writer import TimeseriesWriter

__all__ = ["RecordedSource", "RunSummary", "run_to_dir"]

RecordedSource = Callable[[TraceSink], StreamedRun | None]
"""Streams what the real robot did (a replay's recorded entry) into a sink; None: nothing."""


@dataclass(frozen=True, slots=True)
class RunSummary:
    """A run streamed into its result directory: its metrics, not its rows.

    It has what metrics.json records (results.metrics_file.FinishedRun), as RunResult.

    Attributes:
        runs: one per controller, in the order run (a recorded robot's last).
        metrics, references: per name, as RunResult's.
    """

    inputs: SimInputs
    robot: MobileManipulator
    plant: PlantSettings
    control: ControllerSettings
    runs: tuple[StreamedRun, ...]
    metrics: Mapping[str, ControllerMetrics]
    references: Mapping[str, str]
    source_sha256: str | None = None

    @property
    def duration_s(self) -> float:
        """Longest controller run [s], from the first command."""
        t0 = self.inputs.window_s[0]
        return max(r.t_last_s - t0 for r in self.runs if r.steps)


class _RunSink:
    """A controller's TraceSink: its metrics, timeseries.parquet's rows, the log's spill."""

    def __init__(
        self,
        accumulator: MetricsAccumulator,
        timeseries: TimeseriesWriter,
        spill: TraceSpill,
    ) -> None:
        self.accumulator, self.timeseries, self.spill = accumulator, timeseries, spill

    def write(self, block: ControllerTrace) -> None:
        self.accumulator.add(block)
        self.timeseries.write(block)
        self.spill.write(block)


def _stream(
    robot: MobileManipulator,
    plant: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    out: Path,
    spill_dir: Path,
    controllers: Sequence[str | NamedController],
    on_step: Callable[[int], None] | None,
    recorded: RecordedSource | None,
    block_rows: int,
    tf_rate_hz: float,
) -> tuple[tuple[StreamedRun, ...], dict[str, ControllerMetrics], dict[str, str]]:
    """Run every controller (and the recorded entry) into the files of out."""
    chosen = [named(c) for c in controllers]
    references = {c.name: c.cls.reference for c in chosen}
    timeseries = TimeseriesWriter(out / TIMESERIES_FILE, block_rows)
    runs: list[StreamedRun] = []
    spilled: list[SpilledRun] = []
    metrics: dict[str, ControllerMetrics] = {}
    sources: list[RecordedSource] = [
        partial(
            stream_controller,
            name,
            robot,
            plant,
            control,
            inputs,
            on_step=on_step,
            block_rows=block_rows,
        )
        for name in chosen
    ]
    if recorded is not None:
        sources.append(recorded)
        # measured against r^d(t) as the traditional controller is (replay.recorded)
        references[RECORDED] = TraditionalController.reference
    try:
        for i, source in enumerate(sources):
            reference = TimeReferenceStream(robot, control, inputs)
            acc = MetricsAccumulator(inputs.window_s, reference, robot)
            spill = TraceSpill(spill_dir, f"run{i}")
            streamed = source(_RunSink(acc, timeseries, spill))
            if streamed is None:
                continue
            runs.append(streamed)
            spilled.append(spill.finish(streamed.controller))
            metrics[streamed.controller] = acc.result(streamed.tail_s)
    finally:
        timeseries.close()
    write_trace_log(out / LOG_FILE, robot, spilled, inputs.commands, tf_rate_hz=tf_rate_hz)
    return tuple(runs), metrics, references


def run_to_dir(
    robot: MobileManipulator,
    plant: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    out_dir: Path,
    on_step: Callable[[int], None] | None = None,
    recorded: RecordedSource | None = None,
    source_sha256: str | None = None,
    controllers: Sequence[str | NamedController] = DEFAULT_CONTROLLERS,
    block_rows: int = BLOCK_ROWS,
    tf_rate_hz: float = DEFAULT_TF_RATE_HZ,
) -> RunSummary:
    """results.directory.run and write_result_dir in one pass, in bounded memory.

    Each controller's rows go, a block of core.trace.BLOCK_ROWS at a time while it runs,
    to its metrics (core.metrics.MetricsAccumulator), to timeseries.parquet (one row
    group per block) and to a spill file of what log.mcap needs; log.mcap is written from
    the spill files when every controller has run, then metrics.json. The files are
    those write_result_dir writes for the same run, byte for byte, and like it, they are
    written into a temporary sibling directory moved into place at the end.

    Args:
        recorded: streams the recorded entry of a replay (after the controllers), in
            blocks of block_rows rows.
        controllers: the controllers to run, in order (built-ins' names or NamedControllers).
        block_rows: rows per block, and per row group of timeseries.parquet.
        tf_rate_hz: the most /tf messages a second per controller in log.mcap (> 0).

    Raises:
        CoordtoolError: out_dir cannot be written.
    """
    out_dir = Path(out_dir)
    spill_dir: Path | None = None
    try:
        spill_dir = temp_sibling(out_dir, directory=True)
        with atomic_dir(out_dir) as tmp:
            runs, metrics, references = _stream(
                robot, plant, control, inputs, tmp, spill_dir, controllers, on_step, recorded,
                block_rows, tf_rate_hz,
            )  # fmt: skip
            summary = RunSummary(
                inputs,
                robot,
                plant,
                control,
                runs,
                MappingProxyType(metrics),
                MappingProxyType(references),
                source_sha256,
            )
            write_metrics(tmp / METRICS_FILE, summary)
    except OSError as err:
        raise CoordtoolError(f"{out_dir}: cannot write results ({err})") from err
    finally:
        if spill_dir is not None:
            shutil.rmtree(spill_dir, ignore_errors=True)
    return summary
