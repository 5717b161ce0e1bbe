"""A finished run (traces, metrics, settings) and its result directory, written atomically."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

from coordtool.atomic import atomic_dir
from coordtool.core.control import (
    DEFAULT_CONTROLLERS,
    NamedController,
    TraditionalController,
    named,
)
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs, simulate
from coordtool.core.metrics import ControllerMetrics, controller_metrics, time_reference
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.trace import ControllerTrace
from coordtool.errors import CoordtoolError
from coordtool.logs.mcap_writer import write_trace_log
from coordtool.results.metrics_file import write_metrics
from coordtool.results.schema import LOG_FILE, METRICS_FILE, TIMESERIES_FILE
from coordtool.results.timeseries_writer import timeseries_frame, write_timeseries

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["WRITERS", "RunResult", "run", "write_result_dir"]


@dataclass(frozen=True, slots=True)
class RunResult:
    """Every controller's trace and metrics for one set of inputs and settings.

    Attributes:
        traces: one per controller, in the order run (a recorded robot's last).
        metrics: per name, in the same order.
        references: per name, what its own errors are measured against (the controller
            class's ``reference``: "r^d(t)", "r^d(s*)", ...).
    """

    inputs: SimInputs
    robot: MobileManipulator
    plant: PlantSettings
    control: ControllerSettings
    traces: tuple[ControllerTrace, ...]
    metrics: Mapping[str, ControllerMetrics]
    references: Mapping[str, str]
    source_sha256: str | None = None

    @property
    def duration_s(self) -> float:
        """Longest controller run [s], from the first command."""
        t0 = self.inputs.window_s[0]
        return max(float(tr.t_s[-1]) - t0 for tr in self.traces if tr.steps)

    def timeseries(self) -> pd.DataFrame:
        """All controllers' rows of timeseries.parquet, as one table (a copy of every trace).

        write_result_dir does not use it: it streams the file from the traces.
        """

        return timeseries_frame(self.traces)


def run(
    robot: MobileManipulator,
    plant: PlantSettings,
    control: ControllerSettings,
    inputs: SimInputs,
    on_step: Callable[[int], None] | None = None,
    recorded: ControllerTrace | None = None,
    source_sha256: str | None = None,
    controllers: Sequence[str | NamedController] = DEFAULT_CONTROLLERS,
) -> RunResult:
    """Simulate the controllers on the inputs and compute their metrics.

    Args:
        recorded: what the real robot did, when the inputs come from a log; it gets
            metrics over the same window and is kept beside the controllers.
        controllers: built-in names or NamedControllers (settings.controllers finds
            plug-ins), run in this order.
    """
    chosen = [named(c) for c in controllers]
    traces = simulate(robot, plant, control, inputs, chosen, on_step=on_step)
    references = {c.name: c.cls.reference for c in chosen}
    if recorded is not None:
        traces = (*traces, recorded)
        # measured against r^d(t) as the traditional controller is (replay.recorded)
        references[recorded.controller] = TraditionalController.reference
    ref = time_reference(robot, control, inputs, max(tr.steps for tr in traces))
    metrics = {tr.controller: controller_metrics(tr, inputs.window_s, ref, robot) for tr in traces}
    return RunResult(
        inputs,
        robot,
        plant,
        control,
        traces,
        MappingProxyType(metrics),
        MappingProxyType(references),
        source_sha256,
    )


Writer = Callable[[RunResult, Path], None]


def _write_metrics(result: RunResult, path: Path) -> None:
    write_metrics(path, result)


def _write_timeseries(result: RunResult, path: Path) -> None:
    write_timeseries(path, result.traces)


def _write_log(result: RunResult, path: Path) -> None:
    write_trace_log(path, result.robot, result.traces, result.inputs.commands)


WRITERS: Mapping[str, Writer] = MappingProxyType(
    {
        METRICS_FILE: _write_metrics,
        TIMESERIES_FILE: _write_timeseries,
        LOG_FILE: _write_log,
    }
)


def write_result_dir(
    result: RunResult, out_dir: Path, writers: Mapping[str, Writer] = WRITERS
) -> None:
    """Write every file of WRITERS (metrics.json, timeseries.parquet, log.mcap) into out_dir.

    Everything is written into a temporary sibling directory first and moved into place
    at the end, so a failure leaves no half-written output behind. Each writer streams
    from the traces in bounded pieces: no whole-run table is built.
    """
    out_dir = Path(out_dir)
    try:
        with atomic_dir(out_dir) as tmp:
            for name, writer in writers.items():
                writer(result, tmp / name)
    except OSError as err:
        raise CoordtoolError(f"{out_dir}: cannot write results ({err})") from err
