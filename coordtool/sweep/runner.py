"""``run_one``: one sweep run -> its rows; called directly or as a Dask task."""

from __future__ import annotations

import functools
import time

from coordtool.core.control import NamedController
from coordtool.errors import CoordtoolError
from coordtool.results.directory import run
from coordtool.settings.controllers import resolve_controllers
from coordtool.sweep.params import read_value
from coordtool.sweep.resolve import prepare
from coordtool.sweep.rows import PARAM_COLUMNS, RunStatus, SweepRow, failed_row
from coordtool.sweep.spec import RunSpec, Setting

__all__ = ["error_text", "run_one"]


def error_text(err: BaseException) -> str:
    """One line saying why a run failed (the type name unless it is a coordtool error)."""
    text = " ".join(str(err).split()) or repr(err)
    return text if isinstance(err, CoordtoolError) else f"{type(err).__name__}: {text}"


@functools.lru_cache(maxsize=16)
def _controllers(names: tuple[str, ...]) -> tuple[NamedController, ...]:
    """The run's controllers, found once per process (a plug-in must import on a worker)."""
    return resolve_controllers(names, "controllers")


def run_one(spec: RunSpec) -> tuple[SweepRow, ...]:
    """Run the controllers of one sweep run; never raises for a failing run.

    Deterministic given the spec (the simulation is seeded); the robot is built once per
    process. A run that fails gives one row with status ``failed`` and the error text.

    Args:
        spec: the run.

    Returns:
        One row per controller (and ``recorded`` for a log with measured states), or one
        failed row.
    """
    start = time.perf_counter()
    try:
        prepared = prepare(spec)
        settings = prepared.settings
        result = run(prepared.robot, settings.plant, settings.controller, prepared.inputs,
                     recorded=prepared.recorded, source_sha256=prepared.source_sha256,
                     controllers=_controllers(spec.controllers))  # fmt: skip
    except Exception as err:  # recorded as a failed run, never dropped
        return (failed_row(spec, error_text(err), time.perf_counter() - start),)
    wall_s = time.perf_counter() - start
    values = tuple(Setting(name, read_value(settings, name)) for name in PARAM_COLUMNS)
    return tuple(
        SweepRow(spec, name, RunStatus.OK, None, values, metrics, wall_s)
        for name, metrics in result.metrics.items()
    )
