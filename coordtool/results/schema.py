"""The result directory's format in one place: file names, timeseries columns, metrics keys.

log.mcap's topics are defined beside the one MCAP writer (logs.run_topics, below this
layer) and named here too, so that this module lists the whole output contract.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import Protocol

import numpy as np

from coordtool.logs.run_topics import (
    CONTROLLER_TOPICS,
    JOY_TOPIC,
    ROBOT_DESCRIPTION_TOPIC,
    TF_TOPIC,
    TWIST_TOPIC,
    controller_topic,
    run_topics,
)

__all__ = [
    "CONTROLLER_COLUMN",
    "CONTROLLER_TOPICS",
    "JOY_TOPIC",
    "LOG_FILE",
    "METRICS_FILE",
    "METRICS_SCHEMA",
    "POSE",
    "ROBOT_DESCRIPTION_TOPIC",
    "TF_TOPIC",
    "TIMESERIES_FILE",
    "TWIST_TOPIC",
    "Column",
    "ColumnKind",
    "EventKey",
    "MetricsKey",
    "RobotKey",
    "column_names",
    "controller_topic",
    "field_arrays",
    "run_topics",
    "timeseries_columns",
    "trace_columns",
]

METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.parquet"
LOG_FILE = "log.mcap"
METRICS_SCHEMA = "coordtool.metrics/1"
CONTROLLER_COLUMN = "controller"
POSE = ("x", "y", "z", "roll", "pitch", "yaw")


class ColumnKind(Enum):
    """How a column is stored: float64, or bool (obstacle flags)."""

    FLOAT = "float"
    BOOL = "bool"


@dataclass(frozen=True, slots=True)
class Column:
    """One column of timeseries.parquet and the trace array it comes from.

    Attributes:
        name: the column's name in the file.
        field: the ControllerTrace (and ControllerSeries) attribute holding it.
        index: the column of a 2-D field, None for a 1-D one.
        kind: how it is stored.
    """

    name: str
    field: str
    index: int | None = None
    kind: ColumnKind = ColumnKind.FLOAT

    def values(self, source: object, rows: slice = slice(None)) -> np.ndarray:
        """(K,) view of this column in a trace (or series) for the steps ``rows``."""
        array: np.ndarray = getattr(source, self.field)
        return array[rows] if self.index is None else array[rows, self.index]


_SCALARS = ("e_pos", "e_yaw", "e_rot", "e_contour", "lag", "s_d", "s_star", "s_a", "s_b")


def timeseries_columns(n_joints: int) -> tuple[Column, ...]:
    """Every column of timeseries.parquet but "controller", in file order, for n_joints.

    This is the one list of the columns: the writer, the reader and the report's model
    all follow it. A new column goes here (and into the trace that holds it).
    """
    joints = range(n_joints)
    return (
        Column("t", "t_s"),
        *(Column(c, "pose", i) for i, c in enumerate(POSE)),
        *(Column(f"{c}_d", "pose_ref", i) for i, c in enumerate(POSE)),
        *(Column(name, name) for name in _SCALARS),
        Column("u_l", "u", 0),
        Column("u_r", "u", 1),
        *(Column(f"u_{i + 1}", "u", 2 + i) for i in joints),
        Column("base_x", "base", 0),
        Column("base_y", "base", 1),
        Column("base_theta", "base", 2),
        *(Column(f"q_{i + 1}", "q", i) for i in joints),
        Column("blocked_base", "blocked_base", kind=ColumnKind.BOOL),
        Column("blocked_arm", "blocked_arm", kind=ColumnKind.BOOL),
    )


def column_names(n_joints: int) -> list[str]:
    """Column order of timeseries.parquet, "controller" first, for an arm of n_joints."""
    return [CONTROLLER_COLUMN, *(c.name for c in timeseries_columns(n_joints))]


class _Trace(Protocol):
    @property
    def q(self) -> np.ndarray: ...


def trace_columns(trace: _Trace, rows: slice = slice(None)) -> list[tuple[str, np.ndarray]]:
    """(name, (K,) view) of every column but "controller" of one trace, in file order.

    Args:
        trace: a ControllerTrace (or anything with its arrays).
        rows: the steps wanted (K of them); the arrays are views, not copies.
    """
    return [(c.name, c.values(trace, rows)) for c in timeseries_columns(trace.q.shape[1])]


def field_arrays(columns: Sequence[Column], values: Sequence[np.ndarray]) -> dict[str, np.ndarray]:
    """The trace fields of some columns' values: 1-D fields as they are, 2-D ones stacked.

    Args:
        columns: the columns, e.g. timeseries_columns(n).
        values: (K,) values of each column, in the same order.

    Returns:
        field name -> (K,) or (K, C) array, C the number of its columns.
    """
    out: dict[str, np.ndarray] = {}
    parts: dict[str, list[tuple[int, np.ndarray]]] = {}
    for column, value in zip(columns, values, strict=True):
        if column.index is None:
            out[column.field] = value
        else:
            parts.setdefault(column.field, []).append((column.index, value))
    for name, items in parts.items():
        out[name] = np.column_stack([v for _, v in sorted(items, key=lambda item: item[0])])
    return out


class MetricsKey(StrEnum):
    """The top-level keys of metrics.json (schema METRICS_SCHEMA).

    The file is written and read in results.metrics_file, by these names; each controller's
    entry under CONTROLLERS holds core.metrics.METRIC_NAMES.
    """

    SCHEMA = "schema"
    VERSION = "coordtool_version"
    SCENARIO = "scenario"
    SOURCE = "source"
    SOURCE_SHA256 = "source_sha256"
    DURATION_S = "duration_s"
    WINDOW_S = "window_s"
    EVENTS = "events"
    SEED = "seed"
    RATE_HZ = "rate_hz"
    ROBOT = "robot"
    PLANT = "plant"
    CONTROLLER_SETTINGS = "controller_settings"
    ERROR_REFERENCES = "error_references"  # metric -> what it is measured against
    CONTROLLERS = "controllers"


REFERENCE_KEY = "reference"  # in each CONTROLLERS entry: what its own errors are measured against


class RobotKey(StrEnum):
    """The keys of metrics.json's "robot" table."""

    NAME = "name"
    WHEEL_RADIUS_M = "wheel_radius_m"
    TRACK_WIDTH_M = "track_width_m"
    WHEEL_SPEED_LIMIT = "wheel_speed_limit_rad_s"
    JOINT_VELOCITY_LIMIT = "joint_velocity_limit_rad_s"
    JOINT_NAMES = "joint_names"


class EventKey(StrEnum):
    """The keys of each entry of metrics.json's "events" list."""

    TARGET = "target"
    START = "start"
    END = "end"
