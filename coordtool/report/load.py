"""Read and validate result directories (metrics.json + timeseries.parquet) into Runs."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coordtool.errors import BadResultError
from coordtool.report.model import (
    BlockInterval,
    ControllerMetrics,
    ControllerSeries,
    RobotLimits,
    Run,
    RunInfo,
    Setting,
    SettingsGroup,
    controller_sort_key,
)

__all__ = ["METRICS_SCHEMA", "load_run", "load_runs"]

METRICS_SCHEMA = "coordtool.metrics/1"
METRICS_FILE = "metrics.json"
TIMESERIES_FILE = "timeseries.parquet"

_METRIC_FLOATS = (
    "pos_rms_m",
    "pos_max_m",
    "yaw_rms_rad",
    "yaw_max_rad",
    "rot_rms_rad",
    "rot_max_rad",
    "contour_rms_m",
    "contour_max_m",
    "lag_max_s",
    "cmd_wheel_peak_rad_s",
    "cmd_joint_peak_rad_s",
    "path_completed",
    "tail_s",
)
_FLOAT_COLUMNS = (
    "t",
    "x",
    "y",
    "yaw",
    "x_d",
    "y_d",
    "e_pos",
    "e_yaw",
    "e_rot",
    "e_contour",
    "lag",
    "s_d",
    "s_star",
    "s_a",
    "s_b",
    "u_l",
    "u_r",
    *(f"u_{i}" for i in range(1, 8)),
    "base_x",
    "base_y",
)
_BOOL_COLUMNS = ("blocked_base", "blocked_arm")
_SETTINGS_GROUPS = (("robot", "Robot"), ("plant", "Plant"), ("controller_settings", "Controllers"))


def load_runs(directories: Sequence[Path]) -> tuple[Run, ...]:
    """Load several result directories, giving each a short unique label.

    Args:
        directories: result directories of ``coordtool simulate`` or ``coordtool replay``.

    Returns:
        The runs, in the order given.

    Raises:
        BadResultError: if any directory is missing, malformed or inconsistent.
    """
    if not directories:
        raise BadResultError("no result directory given; expected at least one DIR")
    labels = _unique_labels([Path(d) for d in directories])
    return tuple(load_run(Path(d), label) for d, label in zip(directories, labels, strict=True))


def load_run(directory: Path, label: str | None = None) -> Run:
    """Load one result directory and check its two files agree.

    Args:
        directory: a directory holding metrics.json and timeseries.parquet.
        label: name shown on the page; the directory name by default.

    Returns:
        The validated run.

    Raises:
        BadResultError: one line naming the file at fault and what was expected.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise BadResultError(f"{directory}: not a directory; expected a result directory")
    info = _read_metrics(directory / METRICS_FILE)
    series = _read_timeseries(directory / TIMESERIES_FILE, info)
    return Run(directory=directory, label=label or directory.name, info=info, series=series)


def _unique_labels(directories: list[Path]) -> list[str]:
    """Directory names, extended with parent folders until all are distinct."""
    parts = [d.resolve().parts for d in directories]
    for depth in range(1, max(len(p) for p in parts) + 1):
        labels = ["/".join(p[-depth:]) for p in parts]
        if len(set(labels)) == len(labels):
            return labels
    return [f"{'/'.join(p[-1:])} ({i + 1})" for i, p in enumerate(parts)]


class _Fields:
    """Typed access to a JSON object that names the file and key path on error."""

    def __init__(self, path: Path, obj: object, where: str = "") -> None:
        self.path = path
        self.where = where
        if not isinstance(obj, Mapping):
            raise self.error(where or "top level", "a JSON object")
        self.obj: Mapping[str, object] = obj

    def error(self, key: str, expected: str, got: object = None) -> BadResultError:
        shown = "" if got is None else f", got {json.dumps(got)[:60]}"
        return BadResultError(f"{self.path}: {key!r}: expected {expected}{shown}")

    def _key(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def raw(self, key: str) -> object:
        if key not in self.obj:
            raise BadResultError(f"{self.path}: missing key {self._key(key)!r}")
        return self.obj[key]

    def sub(self, key: str) -> _Fields:
        return _Fields(self.path, self.raw(key), self._key(key))

    def text(self, key: str, optional: bool = False) -> str | None:
        value = self.obj.get(key) if optional else self.raw(key)
        if value is None and optional:
            return None
        if not isinstance(value, str):
            raise self.error(self._key(key), "a string", value)
        return value

    def number(self, key: str, allow_null: bool = False) -> float:
        value = self.raw(key)
        if value is None and allow_null:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(self._key(key), "a number", value)
        return float(value)

    def integer(self, key: str, optional: bool = False) -> int | None:
        value = self.obj.get(key) if optional else self.raw(key)
        if value is None and optional:
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(self._key(key), "an integer", value)
        return value

    def numbers(self, key: str) -> tuple[float, ...]:
        value = self.raw(key)
        if not isinstance(value, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        ):
            raise self.error(self._key(key), "a list of numbers", value)
        return tuple(float(v) for v in value)

    def items(self, key: str) -> list[object]:
        value = self.raw(key)
        if not isinstance(value, list):
            raise self.error(self._key(key), "a list", value)
        return value


def _read_metrics(path: Path) -> RunInfo:
    """Parse and validate metrics.json."""
    if not path.is_file():
        raise BadResultError(
            f"{path.parent}: no {METRICS_FILE}; expected a result directory written by "
            "`coordtool simulate` or `coordtool replay`"
        )
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise BadResultError(f"{path}: not readable JSON ({err})") from err
    top = _Fields(path, doc)
    schema = top.raw("schema")
    if schema != METRICS_SCHEMA:
        raise BadResultError(
            f"{path}: unknown schema {json.dumps(schema)}; expected {json.dumps(METRICS_SCHEMA)}"
        )
    window = top.numbers("window_s")
    if len(window) != 2:
        raise top.error("window_s", "[t_first_command, t_last_command]", list(window))
    events = []
    for i, item in enumerate(top.items("events")):
        ev = _Fields(path, item, f"events[{i}]")
        events.append(
            BlockInterval(
                target=str(ev.text("target")), start_s=ev.number("start"), end_s=ev.number("end")
            )
        )
    robot = top.sub("robot")
    joint_limits = robot.numbers("joint_velocity_limit_rad_s")
    limits = RobotLimits(
        name=str(robot.text("name")),
        wheel_speed_limit_rad_s=robot.number("wheel_speed_limit_rad_s"),
        joint_velocity_limit_rad_s=joint_limits,
    )
    controllers = top.sub("controllers")
    if not controllers.obj:
        raise top.error("controllers", "at least one controller")
    metrics = tuple(
        _controller_metrics(controllers.sub(name), name)
        for name in sorted(controllers.obj, key=controller_sort_key)
    )
    settings = tuple(
        SettingsGroup(title, _flatten(top.obj.get(key)))
        for key, title in _SETTINGS_GROUPS
        if isinstance(top.obj.get(key), Mapping)
    )
    return RunInfo(
        scenario=str(top.text("scenario")),
        source=str(top.text("source", optional=True) or ""),
        source_sha256=top.text("source_sha256", optional=True),
        coordtool_version=str(top.text("coordtool_version")),
        duration_s=top.number("duration_s"),
        window_s=(window[0], window[1]),
        events=tuple(events),
        seed=top.integer("seed", optional=True),
        rate_hz=top.number("rate_hz", allow_null=True),
        robot=limits,
        settings=settings,
        metrics=metrics,
    )


def _controller_metrics(fields: _Fields, name: str) -> ControllerMetrics:
    values = {key: fields.number(key, allow_null=True) for key in _METRIC_FLOATS}
    steps = fields.integer("steps")
    if steps is None or steps < 1:
        raise fields.error(f"controllers.{name}.steps", "a positive integer", steps)
    return ControllerMetrics(name=name, steps=steps, **values)


def _flatten(value: object, prefix: str = "") -> tuple[Setting, ...]:
    """Nested settings as sorted dotted keys with display strings."""
    if isinstance(value, Mapping):
        out: list[Setting] = []
        for key in sorted(value):
            out.extend(_flatten(value[key], f"{prefix}.{key}" if prefix else str(key)))
        return tuple(out)
    if isinstance(value, float):
        text = f"{value:.6g}"
    elif isinstance(value, list):
        text = ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value)
    else:
        text = "null" if value is None else str(value)
    return (Setting(prefix, text),)


def _read_timeseries(path: Path, info: RunInfo) -> tuple[ControllerSeries, ...]:
    """Read the columns the report draws and check them against metrics.json."""
    if not path.is_file():
        raise BadResultError(
            f"{path.parent}: no {TIMESERIES_FILE}; expected it beside metrics.json"
        )
    try:
        schema = pq.read_schema(path)
    except (OSError, pa.ArrowException) as err:
        raise BadResultError(f"{path}: not a readable Parquet file ({err})") from err
    needed = ("controller", *_FLOAT_COLUMNS, *_BOOL_COLUMNS)
    missing = [c for c in needed if c not in schema.names]
    if missing:
        raise BadResultError(
            f"{path}: missing column(s) {', '.join(missing)}; expected the timeseries of "
            f"{METRICS_FILE}'s schema {METRICS_SCHEMA}"
        )
    try:
        table = pq.read_table(path, columns=list(needed))
        names = np.asarray(table.column("controller").to_pylist(), dtype=object)
        columns = {c: _float_column(table, c) for c in _FLOAT_COLUMNS}
        flags = {c: _float_column(table, c) != 0 for c in _BOOL_COLUMNS}
    except (OSError, pa.ArrowException, TypeError, ValueError) as err:
        raise BadResultError(f"{path}: unreadable or non-numeric columns ({err})") from err
    expected = {m.name: m.steps for m in info.metrics}
    found = set(names.tolist())
    if found != set(expected):
        raise BadResultError(
            f"{path}: controllers {sorted(map(str, found))} do not match {METRICS_FILE}'s "
            f"{sorted(expected)}"
        )
    series = []
    for name, steps in expected.items():
        rows = np.flatnonzero(names == name)
        if rows.size != steps:
            raise BadResultError(
                f"{path}: controller {name!r} has {rows.size} rows; expected {steps} "
                f"(steps in {METRICS_FILE})"
            )
        t = columns["t"][rows]
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise BadResultError(f"{path}: controller {name!r}: expected finite, increasing t")
        series.append(_series(name, rows, columns, flags))
    return tuple(series)


def _float_column(table: pa.Table, name: str) -> np.ndarray:
    column = table.column(name)
    if not (pa.types.is_floating(column.type) or pa.types.is_integer(column.type)) and not (
        pa.types.is_boolean(column.type)
    ):
        raise TypeError(f"column {name} has type {column.type}, expected numbers")
    return np.asarray(column.to_numpy(zero_copy_only=False), dtype=np.float64)


def _series(
    name: str, rows: np.ndarray, columns: Mapping[str, np.ndarray], flags: Mapping[str, np.ndarray]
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
        u_joint=np.column_stack([col(f"u_{i}") for i in range(1, 8)]),
        base_x=col("base_x"),
        base_y=col("base_y"),
        blocked_base=flags["blocked_base"][rows],
        blocked_arm=flags["blocked_arm"][rows],
    )
