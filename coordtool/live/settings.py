"""Settings of a live recording, and the record TOML file that sets them."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from coordtool.core.control import DEFAULT_CONTROLLERS, PERCEPTIVE, NamedController, named
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.errors import BadConfigError
from coordtool.live.buttons import ButtonSettings
from coordtool.live.mapping import SpacenavMapping
from coordtool.settings.controllers import resolve_controllers
from coordtool.settings.tables import (
    initial_table,
    integer,
    read_toml,
    settings_from_table,
    table_number,
)

__all__ = ["BOTH", "RecordSettings", "load_record_settings", "record_controllers"]

BOTH = "both"
_KEYS = (
    "rate_hz",
    "controllers",
    "seed",
    "max_catch_up_s",
    "status_every_s",
    "spacenav",
    "buttons",
    "initial",
    "plant",
    "controller",
)


@dataclass(frozen=True, slots=True)
class RecordSettings:
    """Everything a live recording needs besides the robot, the socket and its length.

    Attributes:
        rate_hz: control rate [Hz]; the simulated robot is stepped this often in real time.
        controllers: the controllers driven side by side, found where they are named
            (record_controllers: a built-in, an entry point or module:Class).
        seed: seed of the plant's noise.
        max_catch_up_s: when the loop falls this far behind real time (a stall), it
            restarts its schedule from now instead of running the missed steps at once.
        status_every_s: how often the live status is reported [s].
        spacenav: axis to twist mapping.
        buttons: which buttons block the base or the arm.
        initial_base: (x_b [m], y_b [m], theta_b [rad]) start pose.
        initial_q: start joints [rad]; None = the robot's home posture.
        plant, control: the simulated plant and the controllers' gains.
    """

    rate_hz: float = 100.0
    controllers: tuple[NamedController, ...] = (named(PERCEPTIVE),)
    seed: int = 0
    max_catch_up_s: float = 0.25
    status_every_s: float = 0.1
    spacenav: SpacenavMapping = field(default_factory=SpacenavMapping)
    buttons: ButtonSettings = field(default_factory=ButtonSettings)
    initial_base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    initial_q: tuple[float, ...] | None = None
    plant: PlantSettings = field(default_factory=PlantSettings)
    control: ControllerSettings = field(default_factory=ControllerSettings)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and 1.0 <= self.rate_hz <= 2000.0):
            raise BadConfigError(f"rate_hz = {self.rate_hz}: expected 1..2000 Hz")
        if not self.controllers:
            raise BadConfigError("controller: expected at least one controller")
        if self.seed < 0:
            raise BadConfigError(f"seed = {self.seed}: expected a non-negative integer")
        for name in ("max_catch_up_s", "status_every_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise BadConfigError(f"{name} = {value}: expected seconds > 0")

    @property
    def dt_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz


def record_controllers(names: Iterable[str], where: str) -> tuple[NamedController, ...]:
    """The controllers of names, each a controller's name or both (the paper's two).

    A name is anything settings.controllers.resolve_controller takes: a built-in, an
    entry point or module:Class; they are checked here, where they are given, once (a
    name given twice is run once).

    Raises:
        BadConfigError: one line naming ``where`` and the name.
    """
    texts = (c for n in names for c in (DEFAULT_CONTROLLERS if n == BOTH else (n,)))
    return resolve_controllers(dict.fromkeys(texts), where)


def load_record_settings(path: Path | None) -> RecordSettings:
    """Read a record TOML (docs/record.md); None gives the defaults.

    Raises:
        BadConfigError: naming the file and the key at fault.
    """
    if path is None:
        return RecordSettings()
    data = read_toml(Path(path))
    where = str(path)
    for key in data:
        if key not in _KEYS:
            raise BadConfigError(
                f"{where}: unknown key {key!r}; expected one of {', '.join(sorted(_KEYS))}"
            )
    names = data.get("controllers", PERCEPTIVE)
    if isinstance(names, list) and names and all(isinstance(n, str) for n in names):
        names = tuple(names)
    elif not isinstance(names, str):
        raise BadConfigError(
            f"{where}: controllers = {names!r}: expected a name, a list of names, or 'both'"
        )
    seed = integer(data.get("seed", 0), f"{where} seed")
    initial = initial_table(data, where)
    listed = (names,) if isinstance(names, str) else names
    controllers = record_controllers(listed, f"{where}: controllers")
    return RecordSettings(
        rate_hz=table_number(data, "rate_hz", 100.0, where),
        controllers=controllers,
        seed=seed,
        max_catch_up_s=table_number(data, "max_catch_up_s", 0.25, where),
        status_every_s=table_number(data, "status_every_s", 0.1, where),
        spacenav=settings_from_table(
            SpacenavMapping, data.get("spacenav", {}), f"{where} [spacenav]"
        ),
        buttons=settings_from_table(ButtonSettings, data.get("buttons", {}), f"{where} [buttons]"),
        initial_base=initial.base,
        initial_q=initial.q,
        plant=settings_from_table(PlantSettings, data.get("plant", {}), f"{where} [plant]"),
        control=settings_from_table(
            ControllerSettings, data.get("controller", {}), f"{where} [controller]"
        ),
    )
