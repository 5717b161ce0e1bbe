"""Read and validate metrics.json into a typed RunInfo."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path

from coordtool.core.metrics import METRIC_NAMES, METRICS_SCHEMA
from coordtool.core.metrics import ControllerMetrics as Metrics
from coordtool.errors import BadResultError
from coordtool.results.model import (
    BlockInterval,
    ControllerMetrics,
    RobotLimits,
    RunInfo,
    Setting,
    SettingsGroup,
    controller_sort_key,
)

__all__ = ["METRICS_FILE", "METRICS_SCHEMA", "read_metrics"]

METRICS_FILE = "metrics.json"

_METRIC_FLOATS = tuple(name for name in METRIC_NAMES if name != "steps")
_SETTINGS_GROUPS = (("robot", "Robot"), ("plant", "Plant"), ("controller_settings", "Controllers"))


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


def read_metrics(path: Path) -> RunInfo:
    """Parse and validate metrics.json.

    Args:
        path: the metrics.json file.

    Returns:
        Its typed contents.

    Raises:
        BadResultError: one line naming the file and the key at fault.
    """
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
    return ControllerMetrics(name, Metrics(steps=steps, **values))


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
