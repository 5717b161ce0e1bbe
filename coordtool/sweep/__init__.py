"""Parameter sweeps on Dask: SWEEP.toml -> run specs -> tasks of runs -> sweep.parquet.

Every name's module is imported when first used, so that a Dask worker importing the
task's module does not pay for the client's (Dask client, figures, reports), nor a
command that only needs sweep.plans or sweep.expand for the others.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

# Eager: the function expand shares its module's name, and once coordtool.sweep.expand is
# imported the package's attribute would be that module, which __getattr__ never replaces.
from coordtool.sweep.expand import expand, run_id

if TYPE_CHECKING:
    from coordtool.sweep.engine import ClusterOptions, RunProgress, open_client, run_specs
    from coordtool.sweep.figures import SweepFigure, metric_figure, sweep_figures
    from coordtool.sweep.forkserver import start_worker_server
    from coordtool.sweep.job import SweepOptions, SweepOutcome, sweep_to_dir
    from coordtool.sweep.page import build_sweep_page, write_sweep_report
    from coordtool.sweep.params import PARAMS, Param, ParamTarget, RunSettings
    from coordtool.sweep.parse import load_plan, parse_plan
    from coordtool.sweep.rows import SCHEMA, RunStatus, SweepRow, rows_to_table
    from coordtool.sweep.runner import run_one
    from coordtool.sweep.spec import RunSpec, Setting, SourceKind, SourceRef, SweepPlan
    from coordtool.sweep.store import SWEEP_FILE, SweepStore, read_sweep_table
    from coordtool.sweep.summary import (
        ControllerStats,
        FailedRun,
        MetricCurve,
        SweepSummary,
        controller_stats,
        is_sweep_dir,
        load_sweep,
        metric_curve,
    )

__all__ = [
    "PARAMS",
    "SCHEMA",
    "SWEEP_FILE",
    "ClusterOptions",
    "ControllerStats",
    "FailedRun",
    "MetricCurve",
    "Param",
    "ParamTarget",
    "RunProgress",
    "RunSettings",
    "RunSpec",
    "RunStatus",
    "Setting",
    "SourceKind",
    "SourceRef",
    "SweepFigure",
    "SweepOptions",
    "SweepOutcome",
    "SweepPlan",
    "SweepRow",
    "SweepStore",
    "SweepSummary",
    "build_sweep_page",
    "controller_stats",
    "expand",
    "is_sweep_dir",
    "load_plan",
    "load_sweep",
    "metric_curve",
    "metric_figure",
    "open_client",
    "parse_plan",
    "read_sweep_table",
    "rows_to_table",
    "run_id",
    "run_one",
    "run_specs",
    "start_worker_server",
    "sweep_figures",
    "sweep_to_dir",
    "write_sweep_report",
]

_LAZY = {
    "PARAMS": "coordtool.sweep.params",
    "Param": "coordtool.sweep.params",
    "ParamTarget": "coordtool.sweep.params",
    "RunSettings": "coordtool.sweep.params",
    "load_plan": "coordtool.sweep.parse",
    "parse_plan": "coordtool.sweep.parse",
    "SCHEMA": "coordtool.sweep.rows",
    "RunStatus": "coordtool.sweep.rows",
    "SweepRow": "coordtool.sweep.rows",
    "rows_to_table": "coordtool.sweep.rows",
    "run_one": "coordtool.sweep.runner",
    "RunSpec": "coordtool.sweep.spec",
    "Setting": "coordtool.sweep.spec",
    "SourceKind": "coordtool.sweep.spec",
    "SourceRef": "coordtool.sweep.spec",
    "SweepPlan": "coordtool.sweep.spec",
    "SWEEP_FILE": "coordtool.sweep.store",
    "SweepStore": "coordtool.sweep.store",
    "read_sweep_table": "coordtool.sweep.store",
    "ClusterOptions": "coordtool.sweep.engine",
    "ControllerStats": "coordtool.sweep.summary",
    "FailedRun": "coordtool.sweep.summary",
    "MetricCurve": "coordtool.sweep.summary",
    "RunProgress": "coordtool.sweep.engine",
    "SweepFigure": "coordtool.sweep.figures",
    "SweepOptions": "coordtool.sweep.job",
    "SweepOutcome": "coordtool.sweep.job",
    "SweepSummary": "coordtool.sweep.summary",
    "build_sweep_page": "coordtool.sweep.page",
    "controller_stats": "coordtool.sweep.summary",
    "is_sweep_dir": "coordtool.sweep.summary",
    "load_sweep": "coordtool.sweep.summary",
    "metric_curve": "coordtool.sweep.summary",
    "metric_figure": "coordtool.sweep.figures",
    "open_client": "coordtool.sweep.engine",
    "run_specs": "coordtool.sweep.engine",
    "start_worker_server": "coordtool.sweep.forkserver",
    "sweep_figures": "coordtool.sweep.figures",
    "sweep_to_dir": "coordtool.sweep.job",
    "write_sweep_report": "coordtool.sweep.page",
}


def __getattr__(name: str) -> object:
    """Import a name's module on first use (PEP 562)."""
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    return getattr(importlib.import_module(module), name)
