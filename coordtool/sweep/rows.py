"""Rows of sweep.parquet (one per run and controller) and their fixed Arrow schema."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from enum import StrEnum

import pyarrow as pa

from coordtool.core.metrics import ControllerMetrics
from coordtool.sweep.params import PARAMS
from coordtool.sweep.spec import RunSpec, Setting

__all__ = [
    "METRIC_COLUMNS",
    "PARAM_COLUMNS",
    "SCHEMA",
    "RunStatus",
    "SweepRow",
    "failed_row",
    "rows_to_table",
]


class RunStatus(StrEnum):
    """How a run ended."""

    OK = "ok"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class SweepRow:
    """One row of sweep.parquet.

    Attributes:
        spec: the run.
        controller: the controller's name; None for a failed run (one row, no metrics).
        status: ok or failed.
        error: why the run failed, None when it did not.
        values: every parameter's value in the run (NaN where unknown, e.g. a failed run).
        metrics: the controller's metrics, as in metrics.json; None for a failed run.
        wall_s: wall-clock time of the whole run (both controllers) [s].
    """

    spec: RunSpec
    controller: str | None
    status: RunStatus
    error: str | None
    values: tuple[Setting, ...]
    metrics: ControllerMetrics | None
    wall_s: float


PARAM_COLUMNS: tuple[str, ...] = tuple(PARAMS)
METRIC_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(ControllerMetrics))
_METRIC_TYPES = {f.name: pa.int64() if f.type == "int" else pa.float64()
                 for f in fields(ControllerMetrics)}  # fmt: skip
_PARAM_TYPES = {name: pa.int64() if p.dtype == "int" else pa.float64()
                for name, p in PARAMS.items()}  # fmt: skip
_ID_FIELDS = (
    pa.field("run_id", pa.string(), nullable=False),
    pa.field("run_index", pa.int64(), nullable=False),
    pa.field("source_kind", pa.string(), nullable=False),
    pa.field("source", pa.string(), nullable=False),
    pa.field("robot", pa.string()),
    pa.field("block_target", pa.string(), nullable=False),
    pa.field("controller", pa.string()),
    pa.field("status", pa.string(), nullable=False),
    pa.field("error", pa.string()),
)
SCHEMA = pa.schema(
    [
        *_ID_FIELDS,
        *(pa.field(name, _PARAM_TYPES[name]) for name in PARAM_COLUMNS),
        *(pa.field(name, _METRIC_TYPES[name]) for name in METRIC_COLUMNS),
        pa.field("wall_s", pa.float64()),
    ],
    metadata={"schema": "coordtool.sweep/1"},
)


def failed_row(spec: RunSpec, error: str, wall_s: float) -> SweepRow:
    """The single row of a run that failed: its own values, no metrics."""
    values = tuple(
        Setting(name, math.nan if spec.value(name) is None else spec.value(name))  # type: ignore[arg-type]
        for name in PARAM_COLUMNS
    )
    return SweepRow(spec, None, RunStatus.FAILED, error, values, None, wall_s)


def _param(value: float | int, name: str) -> float | int | None:
    if isinstance(value, float) and math.isnan(value):
        return None
    return int(value) if PARAMS[name].dtype == "int" else float(value)


def rows_to_table(rows: Sequence[SweepRow]) -> pa.Table:
    """The rows as an Arrow table with SCHEMA (NaN parameters and absent metrics are null)."""
    columns: dict[str, list[object]] = {field.name: [] for field in SCHEMA}
    for row in rows:
        spec = row.spec
        ident = {
            "run_id": spec.run_id,
            "run_index": spec.index,
            "source_kind": spec.source.kind.value,
            "source": spec.source.location,
            "robot": spec.robot,
            "block_target": spec.block_target.value,
            "controller": row.controller,
            "status": row.status.value,
            "error": row.error,
        }
        for key, value in ident.items():
            columns[key].append(value)
        by_name = {s.name: s.value for s in row.values}
        for name in PARAM_COLUMNS:
            columns[name].append(_param(by_name.get(name, math.nan), name))
        metrics = None if row.metrics is None else row.metrics.to_json()
        for name in METRIC_COLUMNS:
            columns[name].append(None if metrics is None else metrics[name])
        columns["wall_s"].append(row.wall_s)
    return pa.table(columns, schema=SCHEMA)
