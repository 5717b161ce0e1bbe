"""metrics.json both ways: the document of a finished run, and its validated, typed reading."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from coordtool import __version__
from coordtool.core.control import display_order
from coordtool.core.metrics import LIMIT_METRICS, METRIC_NAMES, METRIC_REFERENCES
from coordtool.core.metrics import ControllerMetrics as Metrics
from coordtool.errors import BadResultError
from coordtool.results.model import (
    BlockInterval,
    ControllerMetrics,
    RobotLimits,
    RunInfo,
    Setting,
    SettingsGroup,
)
from coordtool.results.schema import (
    METRICS_FILE,
    METRICS_SCHEMA,
    REFERENCE_KEY,
    EventKey,
    MetricsKey,
    RobotKey,
)

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator
    from coordtool.core.loop import SimInputs
    from coordtool.core.settings import ControllerSettings, PlantSettings

__all__ = ["metrics_document", "read_metrics", "write_metrics"]

K, R, E = MetricsKey, RobotKey, EventKey

# No metric or setting coordtool writes comes near this; beyond it a value is damage (and
# would break the report's axes)
_MAX_MAGNITUDE = 1e12
_METRIC_FLOATS = tuple(name for name in METRIC_NAMES if name != "steps")
_SETTINGS_GROUPS = (
    (K.ROBOT, "Robot"),
    (K.PLANT, "Plant"),
    (K.CONTROLLER_SETTINGS, "Controllers"),
)


class FinishedRun(Protocol):
    """What metrics.json records of a run (a results.directory.RunResult has it)."""

    @property
    def inputs(self) -> SimInputs: ...
    @property
    def robot(self) -> MobileManipulator: ...
    @property
    def plant(self) -> PlantSettings: ...
    @property
    def control(self) -> ControllerSettings: ...
    @property
    def metrics(self) -> Mapping[str, Metrics]: ...
    @property
    def references(self) -> Mapping[str, str]: ...
    @property
    def source_sha256(self) -> str | None: ...
    @property
    def duration_s(self) -> float: ...


def metrics_document(result: FinishedRun) -> dict[str, object]:
    """The content of metrics.json (schema METRICS_SCHEMA) for a finished run."""
    robot, inputs = result.robot, result.inputs
    return {
        K.SCHEMA: METRICS_SCHEMA,
        K.VERSION: __version__,
        K.SCENARIO: inputs.scenario,
        K.SOURCE: inputs.source,
        K.SOURCE_SHA256: result.source_sha256,
        K.DURATION_S: result.duration_s,
        K.WINDOW_S: list(inputs.window_s),
        K.EVENTS: [
            {E.TARGET: e.target.value, E.START: e.start_s, E.END: e.end_s}
            for e in (() if result.plant.ideal else inputs.events)
        ],
        K.SEED: inputs.seed,
        K.RATE_HZ: inputs.rate_hz,
        K.ROBOT: {
            R.NAME: robot.name,
            R.WHEEL_RADIUS_M: robot.wheel_radius,
            R.TRACK_WIDTH_M: robot.track_width,
            R.WHEEL_SPEED_LIMIT: robot.wheel_speed_limit,
            R.JOINT_VELOCITY_LIMIT: robot.qd_max.tolist(),
            R.JOINT_NAMES: list(robot.joint_names),
        },
        K.PLANT: asdict(result.plant),
        K.CONTROLLER_SETTINGS: asdict(result.control),
        K.ERROR_REFERENCES: dict(METRIC_REFERENCES),
        K.CONTROLLERS: {
            name: {**m.to_json(), REFERENCE_KEY: result.references[name]}
            for name, m in result.metrics.items()
        },
    }


def write_metrics(path: Path, result: FinishedRun) -> None:
    """Write metrics.json of a finished run (to a path in a folder being written atomically).

    Raises:
        OSError: the file cannot be written.
    """
    path.write_text(json.dumps(metrics_document(result), indent=2) + "\n")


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
        if not abs(value) <= _MAX_MAGNITUDE:  # also NaN and Infinity, which json reads
            raise self.error(
                self._key(key), f"a finite number of at most {_MAX_MAGNITUDE:g}", value
            )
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
            isinstance(v, int | float) and not isinstance(v, bool) and abs(v) <= _MAX_MAGNITUDE
            for v in value
        ):
            raise self.error(self._key(key), "a list of finite numbers", value)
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
    except RecursionError as err:
        raise BadResultError(f"{path}: JSON nested too deeply to be a metrics file") from err
    top = _Fields(path, doc)
    schema = top.raw(K.SCHEMA)
    if schema != METRICS_SCHEMA:
        raise BadResultError(
            f"{path}: unknown schema {json.dumps(schema)}; expected {json.dumps(METRICS_SCHEMA)}"
        )
    window = top.numbers(K.WINDOW_S)
    if len(window) != 2:
        raise top.error(K.WINDOW_S, "[t_first_command, t_last_command]", list(window))
    events = []
    for i, item in enumerate(top.items(K.EVENTS)):
        ev = _Fields(path, item, f"{K.EVENTS}[{i}]")
        events.append(
            BlockInterval(
                target=str(ev.text(E.TARGET)), start_s=ev.number(E.START), end_s=ev.number(E.END)
            )
        )
    robot = top.sub(K.ROBOT)
    joint_limits = robot.numbers(R.JOINT_VELOCITY_LIMIT)
    if not joint_limits:
        raise robot.error(
            f"{K.ROBOT}.{R.JOINT_VELOCITY_LIMIT}", "one limit per arm joint (at least one)", []
        )
    limits = RobotLimits(
        name=str(robot.text(R.NAME)),
        wheel_speed_limit_rad_s=robot.number(R.WHEEL_SPEED_LIMIT),
        joint_velocity_limit_rad_s=joint_limits,
    )
    controllers = top.sub(K.CONTROLLERS)
    if not controllers.obj:
        raise top.error(K.CONTROLLERS, "at least one controller")
    metrics = tuple(
        _controller_metrics(controllers.sub(name), name) for name in display_order(controllers.obj)
    )
    settings = tuple(
        SettingsGroup(title, _flatten(top.obj.get(key), where=(path, key)))
        for key, title in _SETTINGS_GROUPS
        if isinstance(top.obj.get(key), Mapping)
    )
    return RunInfo(
        scenario=str(top.text(K.SCENARIO)),
        source=str(top.text(K.SOURCE, optional=True) or ""),
        source_sha256=top.text(K.SOURCE_SHA256, optional=True),
        coordtool_version=str(top.text(K.VERSION)),
        duration_s=top.number(K.DURATION_S),
        window_s=(window[0], window[1]),
        events=tuple(events),
        seed=top.integer(K.SEED, optional=True),
        rate_hz=top.number(K.RATE_HZ, allow_null=True),
        robot=limits,
        settings=settings,
        metrics=metrics,
    )


def _controller_metrics(fields: _Fields, name: str) -> ControllerMetrics:
    # the time_* errors and the limit metrics are newer than the schema: absent in older
    # files, read as NaN
    values = {
        key: fields.number(key, allow_null=True)
        for key in _METRIC_FLOATS
        if key in fields.obj or not (key.startswith("time_") or key in LIMIT_METRICS)
    }
    steps = fields.integer("steps")
    if steps is None or steps < 1:
        raise fields.error(f"{K.CONTROLLERS}.{name}.steps", "a positive integer", steps)
    reference = fields.text(REFERENCE_KEY, optional=True) or ""
    return ControllerMetrics(name, Metrics(steps=steps, **values), reference)


_MAX_SETTINGS_DEPTH = 8  # coordtool writes 2 levels; more is not a metrics file of its


def _flatten(
    value: object, prefix: str = "", *, where: tuple[Path, str], depth: int = 0
) -> tuple[Setting, ...]:
    """Nested settings as sorted dotted keys with display strings."""
    if isinstance(value, Mapping):
        if depth > _MAX_SETTINGS_DEPTH:
            raise BadResultError(
                f"{where[0]}: {where[1]}.{prefix}: nested more than {_MAX_SETTINGS_DEPTH} "
                "levels deep; expected the settings coordtool writes"
            )
        out: list[Setting] = []
        for key in sorted(value, key=str):
            name = f"{prefix}.{key}" if prefix else str(key)
            out.extend(_flatten(value[key], name, where=where, depth=depth + 1))
        return tuple(out)
    if isinstance(value, float):
        text = f"{value:.6g}"
    elif isinstance(value, list):
        text = ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value)
    else:
        text = "null" if value is None else str(value)
    return (Setting(prefix, text),)
