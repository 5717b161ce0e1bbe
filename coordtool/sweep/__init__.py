"""Parameter sweeps on Dask: SWEEP.toml -> run specs -> one task per run -> sweep.parquet."""

from __future__ import annotations

from coordtool.sweep.engine import ClusterOptions, RunProgress, open_client, run_specs
from coordtool.sweep.expand import expand, run_id
from coordtool.sweep.job import SweepOptions, SweepOutcome, sweep_to_dir
from coordtool.sweep.params import PARAMS, Param, ParamTarget, RunSettings
from coordtool.sweep.parse import load_plan, parse_plan
from coordtool.sweep.rows import SCHEMA, RunStatus, SweepRow, rows_to_table
from coordtool.sweep.runner import run_one
from coordtool.sweep.spec import RunSpec, Setting, SourceKind, SourceRef, SweepPlan
from coordtool.sweep.store import SWEEP_FILE, SweepStore, read_sweep_table

__all__ = [
    "PARAMS",
    "SCHEMA",
    "SWEEP_FILE",
    "ClusterOptions",
    "Param",
    "ParamTarget",
    "RunProgress",
    "RunSettings",
    "RunSpec",
    "RunStatus",
    "Setting",
    "SourceKind",
    "SourceRef",
    "SweepOptions",
    "SweepOutcome",
    "SweepPlan",
    "SweepRow",
    "SweepStore",
    "expand",
    "load_plan",
    "open_client",
    "parse_plan",
    "read_sweep_table",
    "rows_to_table",
    "run_id",
    "run_one",
    "run_specs",
    "sweep_to_dir",
]
