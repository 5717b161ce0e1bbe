"""Read timeseries.parquet into per-controller series and check it against metrics.json."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coordtool.errors import BadResultError
from coordtool.results.metrics_file import METRICS_FILE, METRICS_SCHEMA
from coordtool.results.model import ControllerSeries, RunInfo

__all__ = ["TIMESERIES_FILE", "read_timeseries"]

TIMESERIES_FILE = "timeseries.parquet"


def _float_columns(n_joints: int) -> tuple[str, ...]:
    """The numeric columns the report draws, for an arm of n_joints."""
    return (
        "t", "x", "y", "yaw", "x_d", "y_d", "e_pos", "e_yaw", "e_rot", "e_contour", "lag",
        "s_d", "s_star", "s_a", "s_b", "u_l", "u_r",
        *(f"u_{i}" for i in range(1, n_joints + 1)),
        "base_x", "base_y",
    )  # fmt: skip


_BOOL_COLUMNS = ("blocked_base", "blocked_arm")


def read_timeseries(path: Path, info: RunInfo) -> tuple[ControllerSeries, ...]:
    """Read the columns the report draws and check them against metrics.json.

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
    float_columns = _float_columns(n_joints)
    needed = ("controller", *float_columns, *_BOOL_COLUMNS)
    missing = [c for c in needed if c not in schema.names]
    if missing:
        raise BadResultError(
            f"{path}: missing column(s) {', '.join(missing)}; expected the timeseries of "
            f"{METRICS_FILE}'s schema {METRICS_SCHEMA}"
        )
    try:
        table = pq.read_table(path, columns=list(needed))
        encoded = table.column("controller").combine_chunks().dictionary_encode()
        codes = np.asarray(encoded.indices.to_numpy(zero_copy_only=False))
        labels = [str(v) for v in encoded.dictionary.to_pylist()]
        columns = {c: _float_column(table, c) for c in float_columns}
        flags = {c: _float_column(table, c) != 0 for c in _BOOL_COLUMNS}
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
        t = columns["t"][rows]
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise BadResultError(f"{path}: controller {name!r}: expected finite, increasing t")
        series.append(_series(name, rows, columns, flags, n_joints))
    return tuple(series)


def _float_column(table: pa.Table, name: str) -> np.ndarray:
    column = table.column(name)
    if not (pa.types.is_floating(column.type) or pa.types.is_integer(column.type)) and not (
        pa.types.is_boolean(column.type)
    ):
        raise TypeError(f"column {name} has type {column.type}, expected numbers")
    return np.asarray(column.to_numpy(zero_copy_only=False), dtype=np.float64)


def _series(
    name: str,
    rows: np.ndarray,
    columns: Mapping[str, np.ndarray],
    flags: Mapping[str, np.ndarray],
    n_joints: int,
) -> ControllerSeries:
    def col(key: str) -> np.ndarray:
        return columns[key][rows]

    return ControllerSeries(
        name=name,
        t=col("t"),
        x=col("x"),
        y=col("y"),
        yaw=col("yaw"),
        x_d=col("x_d"),
        y_d=col("y_d"),
        e_pos=col("e_pos"),
        e_yaw=col("e_yaw"),
        e_rot=col("e_rot"),
        e_contour=col("e_contour"),
        lag=col("lag"),
        s_d=col("s_d"),
        s_star=col("s_star"),
        s_a=col("s_a"),
        s_b=col("s_b"),
        u_wheel=np.column_stack([col("u_l"), col("u_r")]),
        u_joint=np.column_stack([col(f"u_{i}") for i in range(1, n_joints + 1)]),
        base_x=col("base_x"),
        base_y=col("base_y"),
        blocked_base=flags["blocked_base"][rows],
        blocked_arm=flags["blocked_arm"][rows],
    )
