"""Read and validate SWEEP.toml into a SweepPlan; every error names the file and the key."""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from pathlib import Path

from coordtool.core.commands import BlockTarget
from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.errors import BadConfigError
from coordtool.scenarios import BUILTIN_SCENARIOS
from coordtool.settings.controllers import resolve_controllers
from coordtool.settings.tables import number, read_toml
from coordtool.sweep.params import PARAMS
from coordtool.sweep.spec import (
    Choice,
    GridAxis,
    LogUniform,
    RandomAxis,
    Setting,
    SourceKind,
    SourceRef,
    SweepPlan,
    Uniform,
)

__all__ = ["load_plan", "parse_plan", "plan_controllers"]

_TOP_KEYS = ("scenario", "logs", "robot", "block_target", "controllers", "fixed", "grid",
             "random")  # fmt: skip
_RANDOM_KEYS = ("draws", "draw_seed")


def load_plan(path: Path) -> SweepPlan:
    """Read a SWEEP.toml file.

    Raises:
        BadConfigError: one line naming the file and the key at fault.
    """
    path = Path(path)
    return parse_plan(read_toml(path), path)


def parse_plan(data: Mapping[str, object], path: Path) -> SweepPlan:
    """Validate the content of a SWEEP.toml read from ``path`` (paths resolve next to it).

    Raises:
        BadConfigError: one line naming the file and the key at fault.
    """
    where = str(path)
    for key in data:
        if key not in _TOP_KEYS:
            raise BadConfigError(_unknown(where, key, _TOP_KEYS, "key"))
    sources = _sources(data, path)
    robot = data.get("robot")
    if robot is not None and not isinstance(robot, str):
        raise BadConfigError(f"{where}: robot = {robot!r}: expected a path to a robot TOML")
    robot_path = None if robot is None else _existing(path, robot, f"{where}: robot")
    target_text = data.get("block_target", BlockTarget.BASE.value)
    try:
        block_target = BlockTarget(target_text if isinstance(target_text, str) else "")
    except ValueError as err:
        raise BadConfigError(
            f"{where}: block_target = {target_text!r}: expected 'base' or 'arm'"
        ) from err

    controllers = plan_controllers(data, where)
    if "controllers" in data:
        resolve_controllers(controllers, f"{where}: controllers")  # each worker resolves again
    fixed_table = _table(data, "fixed", where)
    grid_table = _table(data, "grid", where)
    random_table = _table(data, "random", where)
    seen: dict[str, str] = {}
    for section, table in (("fixed", fixed_table), ("grid", grid_table)):
        for name in table:
            _check_name(where, section, name, seen)
    for name in random_table:
        if name not in _RANDOM_KEYS:
            _check_name(where, "random", name, seen)

    fixed = tuple(
        Setting(name, _param_value(value, name, f"{where} [fixed] {name}"))
        for name, value in fixed_table.items()
    )
    grid = tuple(_grid_axis(name, value, f"{where} [grid] {name}")
                 for name, value in grid_table.items())  # fmt: skip
    random = tuple(
        RandomAxis(name, _law(name, value, f"{where} [random] {name}"))
        for name, value in random_table.items()
        if name not in _RANDOM_KEYS
    )
    draws = random_table.get("draws", 0)
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 0:
        raise BadConfigError(f"{where} [random] draws = {draws!r}: expected an integer >= 0")
    if random and draws == 0:
        raise BadConfigError(f"{where} [random] draws: missing; expected how many draws (>= 1)")
    if draws and not random:
        raise BadConfigError(f"{where} [random] draws = {draws}: no parameter to draw")
    draw_seed = random_table.get("draw_seed", 0)
    if isinstance(draw_seed, bool) or not isinstance(draw_seed, int) or draw_seed < 0:
        raise BadConfigError(
            f"{where} [random] draw_seed = {draw_seed!r}: expected an integer >= 0"
        )
    return SweepPlan(where, sources, robot_path, block_target, fixed, grid, draws, draw_seed,
                     random, controllers)  # fmt: skip


def plan_controllers(data: Mapping[str, object], where: str) -> tuple[str, ...]:
    """The ``controllers`` of a SWEEP.toml's content, as named (the default when absent).

    Only checks they are names (``parse_plan`` also resolves them).

    Raises:
        BadConfigError: not a name or a non-empty list of names, naming ``where``.
    """
    if "controllers" not in data:
        return DEFAULT_CONTROLLERS
    return _names(data["controllers"], f"{where}: controllers")


def _unknown(where: str, key: str, known: tuple[str, ...] | list[str], what: str) -> str:
    close = difflib.get_close_matches(key, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{where}: unknown {what} {key!r}{hint}; expected one of {', '.join(known)}"


def _check_name(where: str, section: str, name: str, seen: dict[str, str]) -> None:
    if name not in PARAMS:
        known = [*PARAMS, *_RANDOM_KEYS] if section == "random" else list(PARAMS)
        raise BadConfigError(_unknown(f"{where} [{section}]", name, known, "parameter"))
    if name in seen:
        raise BadConfigError(
            f"{where} [{section}] {name}: already in [{seen[name]}]; give a parameter once"
        )
    seen[name] = section


def _table(data: Mapping[str, object], key: str, where: str) -> Mapping[str, object]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise BadConfigError(f"{where}: {key} must be a table [{key}]")
    return value


def _existing(base: Path, text: str, where: str) -> str:
    path = Path(text).expanduser()
    path = path if path.is_absolute() else base.parent / path
    if not path.exists():
        raise BadConfigError(f"{where} = {text!r}: no such file ({path})")
    return str(path.resolve())


def _names(value: object, where: str) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items or not all(isinstance(v, str) for v in items):
        raise BadConfigError(f"{where} = {value!r}: expected a name or a non-empty list of names")
    return tuple(items)


def _sources(data: Mapping[str, object], path: Path) -> tuple[SourceRef, ...]:
    where = str(path)
    if ("scenario" in data) == ("logs" in data):
        raise BadConfigError(f"{where}: give either scenario or logs (exactly one)")
    if "scenario" in data:
        refs = []
        for name in _names(data["scenario"], f"{where}: scenario"):
            location = (name if name in BUILTIN_SCENARIOS
                        else _existing(path, name, f"{where}: scenario"))  # fmt: skip
            refs.append(SourceRef(SourceKind.SCENARIO, location))
        return tuple(dict.fromkeys(refs))
    logs = _names(data["logs"], f"{where}: logs")
    refs = [SourceRef(SourceKind.LOG, _existing(path, log, f"{where}: logs")) for log in logs]
    return tuple(dict.fromkeys(refs))


def _param_value(value: object, name: str, where: str) -> float | int:
    """A value of parameter ``name`` by the number rule; an int parameter's is a whole >= 0."""
    real = number(value, where)
    if PARAMS[name].dtype == "int":
        if real != int(real) or real < 0:
            raise BadConfigError(f"{where} = {value!r}: expected a non-negative integer")
        return int(real)
    return real


def _grid_axis(name: str, value: object, where: str) -> GridAxis:
    if isinstance(value, Mapping):
        if set(value) != {"start", "stop", "num"}:
            raise BadConfigError(
                f"{where}: expected a list of values or a table {{start, stop, num}}"
            )
        start = number(value["start"], f"{where}.start")
        stop = number(value["stop"], f"{where}.stop")
        num = value["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise BadConfigError(f"{where}.num = {num!r}: expected an integer >= 1")
        step = (stop - start) / (num - 1) if num > 1 else 0.0
        raw: list[object] = [round(start + i * step, 12) for i in range(num)]
    elif isinstance(value, list) and value:
        raw = list(value)
    else:
        raise BadConfigError(
            f"{where} = {value!r}: expected a non-empty list of values or {{start, stop, num}}"
        )
    values = tuple(_param_value(v, name, where) for v in raw)
    if len(set(values)) != len(values):
        raise BadConfigError(f"{where} = {list(values)!r}: repeated value")
    return GridAxis(name, values)


def _law(name: str, value: object, where: str) -> Uniform | LogUniform | Choice:
    if not isinstance(value, Mapping):
        raise BadConfigError(
            f"{where} = {value!r}: expected {{low, high}}, {{low, high, log = true}} "
            "or {choices = [...]}"
        )
    keys = set(value)
    if keys == {"choices"}:
        choices = value["choices"]
        if not isinstance(choices, list) or not choices:
            raise BadConfigError(f"{where}.choices = {choices!r}: expected a non-empty list")
        return Choice(tuple(_param_value(v, name, f"{where}.choices") for v in choices))
    if keys not in ({"low", "high"}, {"low", "high", "log"}):
        raise BadConfigError(
            f"{where}: keys {sorted(keys)}: expected {{low, high}}, {{low, high, log = true}} "
            "or {choices = [...]}"
        )
    low = _param_value(value["low"], name, f"{where}.low")
    high = _param_value(value["high"], name, f"{where}.high")
    if not low < high:
        raise BadConfigError(f"{where}: low = {low}, high = {high}: expected low < high")
    log = value.get("log", False)
    if not isinstance(log, bool):
        raise BadConfigError(f"{where}.log = {log!r}: expected true or false")
    if not log:
        return Uniform(float(low), float(high))
    if PARAMS[name].dtype == "int" or low <= 0:
        raise BadConfigError(f"{where}: log = true needs a real parameter and low > 0")
    return LogUniform(float(low), float(high))
