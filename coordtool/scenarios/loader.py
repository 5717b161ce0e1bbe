"""Scenario TOML files: command generator, events, initial state, plant and controller settings."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from coordtool.core.commands import BlockEvent, BlockTarget, Commands, InitialState
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs
from coordtool.core.run_limits import check_run_size
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.errors import BadConfigError
from coordtool.scenarios.generators import GENERATORS, ConstantCommands, SpaceballCommands, generate
from coordtool.settings.tables import (
    initial_table,
    integer,
    read_toml,
    settings_from_table,
    table_number,
)

__all__ = ["BUILTIN_SCENARIOS", "Scenario", "build_inputs", "load_scenario"]

SCENARIO_DIR = Path(__file__).parent
BUILTIN_SCENARIOS = ("straight-line", "spaceball")
_KEYS = {
    "name",
    "duration_s",
    "seed",
    "rate_hz",
    "tail_max_s",
    "commands",
    "events",
    "initial",
    "plant",
    "controller",
}


@dataclass(frozen=True, slots=True)
class Scenario:
    """A validated scenario file.

    Attributes:
        initial_base: (x_b, y_b, theta_b) start pose; initial_q: joints, None = robot home.
    """

    name: str
    source: Path
    duration_s: float
    seed: int
    rate_hz: float
    tail_max_s: float
    commands: ConstantCommands | SpaceballCommands
    events: tuple[BlockEvent, ...]
    initial_base: tuple[float, float, float]
    initial_q: tuple[float, ...] | None
    plant: PlantSettings
    controller: ControllerSettings


def load_scenario(name_or_path: str | Path, label: str = "scenario") -> Scenario:
    """A built-in scenario by name (straight-line, spaceball) or a user's TOML file.

    ``label`` names the choice in messages (e.g. the command line's --scenario).
    """
    text = str(name_or_path)
    path = SCENARIO_DIR / f"{text}.toml" if text in BUILTIN_SCENARIOS else Path(text)
    try:
        found = path.exists()
    except OSError as err:
        raise BadConfigError(f"{label} {text[:80]!r}: cannot be used ({err.strerror})") from err
    if not found:
        raise BadConfigError(
            f"{label} {text!r}: no such file; built-in scenarios are {', '.join(BUILTIN_SCENARIOS)}"
        )
    data = read_toml(path)
    where = str(path)
    for key in data:
        if key not in _KEYS:
            raise BadConfigError(
                f"{where}: unknown key {key!r}; expected one of {', '.join(sorted(_KEYS))}"
            )
    duration = table_number(data, "duration_s", 15.0, where)
    rate = table_number(data, "rate_hz", 100.0, where)
    tail = table_number(data, "tail_max_s", 20.0, where)
    if duration <= 0:
        raise BadConfigError(f"{where}: duration_s = {duration}: expected a positive number")
    if rate <= 0:
        raise BadConfigError(f"{where}: rate_hz = {rate}: expected a positive number")
    seed = integer(data.get("seed", 0), f"{where} seed")

    commands = data.get("commands", {})
    if not isinstance(commands, dict):
        raise BadConfigError(f"{where}: commands = {commands!r:.60}: expected a table [commands]")
    commands_table = dict(commands)
    kind = commands_table.pop("kind", None)
    if not isinstance(kind, str) or kind not in GENERATORS:
        raise BadConfigError(
            f"{where} [commands] kind = {kind!r}: expected one of {', '.join(GENERATORS)}"
        )
    spec_cls = GENERATORS[kind][0]
    generator: ConstantCommands | SpaceballCommands = settings_from_table(
        spec_cls, commands_table, f"{where} [commands]"
    )

    events_list = data.get("events", [])
    if not isinstance(events_list, list):
        raise BadConfigError(f"{where}: events must be an array of tables [[events]]")
    events = tuple(_event(e, f"{where} [[events]] #{i + 1}") for i, e in enumerate(events_list))

    initial = initial_table(data, where)

    return Scenario(
        name=str(data.get("name", path.stem)),
        source=path,
        duration_s=duration,
        seed=seed,
        rate_hz=rate,
        tail_max_s=tail,
        commands=generator,
        events=events,
        initial_base=initial.base,
        initial_q=initial.q,
        plant=settings_from_table(PlantSettings, data.get("plant", {}), f"{where} [plant]"),
        controller=settings_from_table(
            ControllerSettings, data.get("controller", {}), f"{where} [controller]"
        ),
    )


def _event(table: Any, where: str) -> BlockEvent:
    if not isinstance(table, dict) or set(table) != {"target", "start", "end"}:
        raise BadConfigError(f"{where}: expected target, start and end")
    try:
        target = BlockTarget(table["target"])
    except ValueError as err:
        raise BadConfigError(
            f"{where}: target = {table['target']!r}: expected 'base' or 'arm'"
        ) from err
    return BlockEvent(
        target, table_number(table, "start", 0, where), table_number(table, "end", 0, where)
    )


def _commands(scenario: Scenario, duration_s: float, rate_hz: float, seed: int) -> Commands:
    try:
        return generate(scenario.commands, duration_s, rate_hz, seed)
    except BadConfigError as err:  # name the file: the stream knows no source
        raise BadConfigError(f"{scenario.source} [commands]: {err}") from err


def build_inputs(
    scenario: Scenario,
    robot: MobileManipulator,
    *,
    duration_s: float | None = None,
    seed: int | None = None,
    rate_hz: float | None = None,
    events: tuple[BlockEvent, ...] | None = None,
    overrides_label: str = "duration_s/rate_hz",
) -> SimInputs:
    """The closed-loop inputs of a scenario, with the caller's overrides applied.

    ``overrides_label`` names duration_s and rate_hz in messages when either is given
    (e.g. the command line's --duration/--rate); else the scenario's file is named.
    """
    duration = scenario.duration_s if duration_s is None else duration_s
    if not (math.isfinite(duration) and duration > 0):
        raise BadConfigError(f"duration_s {duration}: expected a positive number of seconds")
    rate = scenario.rate_hz if rate_hz is None else rate_hz
    if not (math.isfinite(rate) and rate > 0):
        raise BadConfigError(f"rate_hz {rate}: expected a positive number of Hz")
    given = duration_s is not None or rate_hz is not None
    check_run_size(duration, rate, overrides_label if given else str(scenario.source))
    seed = scenario.seed if seed is None else seed
    if seed < 0:
        raise BadConfigError(f"seed {seed}: expected a non-negative integer")
    q = robot.home if scenario.initial_q is None else np.asarray(scenario.initial_q)
    if q.size != robot.n_joints:
        raise BadConfigError(
            f"{scenario.source} [initial] q has {q.size} values, "
            f"the robot has {robot.n_joints} joints"
        )
    return SimInputs(
        scenario=scenario.name,
        source=str(scenario.source),
        commands=_commands(scenario, duration, rate, seed),
        initial=InitialState(np.asarray(scenario.initial_base, float), q.astype(float)),
        events=scenario.events if events is None else events,
        rate_hz=rate,
        tail_max_s=scenario.tail_max_s,
        seed=seed,
    )
