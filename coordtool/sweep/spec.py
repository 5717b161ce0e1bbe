"""Typed sweep plans (a parsed SWEEP.toml) and the run specifications they expand into."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from coordtool.core.commands import BlockTarget
from coordtool.core.control import DEFAULT_CONTROLLERS

__all__ = [
    "Choice",
    "GridAxis",
    "LogUniform",
    "RandomAxis",
    "RunSpec",
    "Setting",
    "SourceKind",
    "SourceRef",
    "SweepPlan",
    "Uniform",
]


class SourceKind(StrEnum):
    """Where a run's operator commands come from."""

    SCENARIO = "scenario"
    LOG = "log"


@dataclass(frozen=True, slots=True)
class SourceRef:
    """A base scenario (built-in name or TOML path) or a log to replay.

    Attributes:
        kind: scenario or log.
        location: built-in scenario name, or an absolute path (must exist on the workers).
    """

    kind: SourceKind
    location: str


@dataclass(frozen=True, slots=True)
class Setting:
    """One parameter value of a run (name from ``coordtool.sweep.params.PARAMS``)."""

    name: str
    value: float | int


@dataclass(frozen=True, slots=True)
class GridAxis:
    """A parameter taking each of its values in turn (cartesian product with other axes)."""

    name: str
    values: tuple[float | int, ...]


@dataclass(frozen=True, slots=True)
class Uniform:
    """Uniform draws in [low, high] (integers for integer parameters)."""

    low: float
    high: float


@dataclass(frozen=True, slots=True)
class LogUniform:
    """Draws whose logarithm is uniform in [log low, log high]; low > 0."""

    low: float
    high: float


@dataclass(frozen=True, slots=True)
class Choice:
    """Draws picked uniformly from a list of values."""

    values: tuple[float | int, ...]


@dataclass(frozen=True, slots=True)
class RandomAxis:
    """A parameter drawn at random, one value per draw, from its own seeded stream."""

    name: str
    law: Uniform | LogUniform | Choice


@dataclass(frozen=True, slots=True)
class SweepPlan:
    """A validated SWEEP.toml.

    Runs are sources x grid product x draws; fixed values apply to every run.

    Attributes:
        path: the SWEEP.toml read (for messages).
        sources: base scenarios or logs, one after the other.
        robot: robot TOML (absolute path), None for the shipped msu robot.
        block_target: the subsystem the swept obstacle (block_start_s, block_length_s) stops.
        fixed: values applied to every run.
        grid: axes of the cartesian product, in file order.
        draws: number of random draws (0 when there are no random axes).
        draw_seed: seed of the random draws.
        random: the randomly drawn axes.
        controllers: the controllers every run runs, as named (settings.controllers).
    """

    path: str
    sources: tuple[SourceRef, ...]
    robot: str | None
    block_target: BlockTarget
    fixed: tuple[Setting, ...]
    grid: tuple[GridAxis, ...]
    draws: int
    draw_seed: int
    random: tuple[RandomAxis, ...]
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS


@dataclass(frozen=True, slots=True)
class RunSpec:
    """One run of a sweep: deterministic given its fields (its id is a hash of them).

    Attributes:
        run_id: 16 hex digits, a hash of source, robot, block target and settings.
        index: position in the sweep (for ordering only; not part of the id).
        source: the base scenario or the log.
        robot: robot TOML, None for the shipped robot.
        block_target: the subsystem the swept obstacle stops.
        settings: the parameter values, sorted by name.
        controllers: the controllers it runs, as named (not part of the id).
    """

    run_id: str
    index: int
    source: SourceRef
    robot: str | None
    block_target: BlockTarget
    settings: tuple[Setting, ...]
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS

    def value(self, name: str) -> float | int | None:
        """The value this run gives a parameter, None when it keeps the base's."""
        return next((s.value for s in self.settings if s.name == name), None)
