"""Parameter sweeps on Dask: SWEEP.toml -> run specs -> one task per run -> sweep.parquet."""

from __future__ import annotations

from coordtool.sweep.engine import ClusterOptions, RunProgress, open_client, run_specs
from coordtool.sweep.expand import expand, run_id
from coordtool.sweep.figures import SweepFigure, metric_figure, sweep_figures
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
    "sweep_figures",
    "sweep_to_dir",
    "write_sweep_report",
]
