"""Read timeseries.parquet into per-controller series and check it against metrics.json."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coordtool.errors import BadResultError
from coordtool.results.model import ControllerSeries, RunInfo
from coordtool.results.schema import (
    CONTROLLER_COLUMN,
    METRICS_FILE,
    METRICS_SCHEMA,
    TIMESERIES_FILE,
    Column,
    ColumnKind,
    field_arrays,
    timeseries_columns,
)

__all__ = ["read_timeseries"]


def read_timeseries(path: Path, info: RunInfo) -> tuple[ControllerSeries, ...]:
    """Read every column of the schema and check the file against metrics.json.

    Args:
        path: the timeseries.parquet file.
        info: the run's metrics.json contents (controllers and their step counts).

    Returns:
        One series per controller, in the order of ``info.metrics``.

    Raises:
        BadResultError: one line naming the file and what does not match.
    """
    if not path.is_file():
        raise BadResultError(
            f"{path.parent}: no {TIMESERIES_FILE}; expected it beside metrics.json"
        )
    try:
        schema = pq.read_schema(path)
    except (OSError, pa.ArrowException) as err:
        raise BadResultError(f"{path}: not a readable Parquet file ({err})") from err
    n_joints = len(info.robot.joint_velocity_limit_rad_s)
    columns = timeseries_columns(n_joints)
    needed = (CONTROLLER_COLUMN, *(c.name for c in columns))
    missing = [c for c in needed if c not in schema.names]
    if missing:
        raise BadResultError(
            f"{path}: missing column(s) {', '.join(missing)}; expected the timeseries of "
            f"{METRICS_FILE}'s schema {METRICS_SCHEMA}"
        )
    try:
        table = pq.read_table(path, columns=list(needed))
        encoded = table.column(CONTROLLER_COLUMN).combine_chunks().dictionary_encode()
        codes = np.asarray(encoded.indices.to_numpy(zero_copy_only=False))
        labels = [str(v) for v in encoded.dictionary.to_pylist()]
        values = [_column(table, c) for c in columns]
    except (OSError, pa.ArrowException, TypeError, ValueError) as err:
        raise BadResultError(f"{path}: unreadable or non-numeric columns ({err})") from err
    expected = {m.name: m.values.steps for m in info.metrics}
    found = set(labels)
    if found != set(expected):
        raise BadResultError(
            f"{path}: controllers {sorted(map(str, found))} do not match {METRICS_FILE}'s "
            f"{sorted(expected)}"
        )
    series = []
    for name, steps in expected.items():
        rows = np.flatnonzero(codes == labels.index(name))
        if rows.size != steps:
            raise BadResultError(
                f"{path}: controller {name!r} has {rows.size} rows; expected {steps} "
                f"(steps in {METRICS_FILE})"
            )
        arrays = field_arrays(columns, [v[rows] for v in values])
        t = arrays["t_s"]
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise BadResultError(f"{path}: controller {name!r}: expected finite, increasing t")
        series.append(ControllerSeries(name=name, **arrays))
    return tuple(series)


def _column(table: pa.Table, column: Column) -> np.ndarray:
    """A column as float64 (bool for flags: any non-zero number is set)."""
    data = table.column(column.name)
    kind = data.type
    if not (pa.types.is_floating(kind) or pa.types.is_integer(kind) or pa.types.is_boolean(kind)):
        raise TypeError(f"column {column.name} has type {kind}, expected numbers")
    values = np.asarray(data.to_numpy(zero_copy_only=False), dtype=np.float64)
    return values != 0 if column.kind is ColumnKind.BOOL else values
