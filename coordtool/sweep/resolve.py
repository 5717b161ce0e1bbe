"""A RunSpec -> the robot, settings and inputs of its run (cached per process)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType

from coordtool.core.commands import BlockTarget
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.trace import ControllerTrace
from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.scenarios import BUILTIN_SCENARIOS, Scenario, build_inputs, load_scenario
from coordtool.settings.robot import load_robot
from coordtool.sweep.cache import StampedCache
from coordtool.sweep.logs import prepare_log
from coordtool.sweep.params import PARAMS, RunSettings, apply_value, apply_values
from coordtool.sweep.spec import (
    Choice,
    LogUniform,
    RunSpec,
    SourceKind,
    SourceRef,
    SweepPlan,
    Uniform,
)

__all__ = ["PreparedRun", "base_settings", "cached_robot", "check_plan", "prepare", "settings_of"]


@dataclass(frozen=True, slots=True)
class PreparedRun:
    """What ``coordtool.results.directory.run`` needs for one run of a sweep.

    Attributes:
        settings: the run's effective settings (scenario defaults filled in).
        recorded: the robot's own trace, when replaying a log that has one.
    """

    robot: MobileManipulator
    settings: RunSettings
    inputs: SimInputs
    recorded: ControllerTrace | None = None
    source_sha256: str | None = None


def _robot_files(path: str | None, robot: MobileManipulator) -> tuple[str, ...]:
    return () if path is None else (path, str(robot.config.urdf_path))


_ROBOTS: StampedCache[str | None, MobileManipulator] = StampedCache(load_robot, _robot_files, 8)


def cached_robot(path: str | None) -> MobileManipulator:
    """The robot of a TOML path (None: the shipped one), built once per process.

    It holds a Pinocchio model, so it is never pickled: each worker builds its own, and
    builds it again when the robot TOML or its URDF changes (a worker outlives a sweep).
    """
    return _ROBOTS.get(path)


def _scenario_files(location: str, scenario: Scenario) -> tuple[str, ...]:
    return () if location in BUILTIN_SCENARIOS else (location,)


_SCENARIOS: StampedCache[str, Scenario] = StampedCache(load_scenario, _scenario_files, 64)


def _scenario(location: str) -> Scenario:
    return _SCENARIOS.get(location)


def _scenario_base(source: SourceRef, block_target: BlockTarget) -> RunSettings:
    scenario = _scenario(source.location)
    own = [e for e in scenario.events if e.target is block_target]
    return RunSettings(
        plant=scenario.plant,
        controller=scenario.controller,
        seed=scenario.seed,
        duration_s=scenario.duration_s,
        rate_hz=scenario.rate_hz,
        block_target=block_target,
        block_start_s=own[0].start_s if own else None,
        block_length_s=own[0].end_s - own[0].start_s if own else None,
    )


def _log_base(source: SourceRef, block_target: BlockTarget) -> RunSettings:
    return RunSettings(PlantSettings(), ControllerSettings(), block_target=block_target)


_BASES: Mapping[SourceKind, Callable[[SourceRef, BlockTarget], RunSettings]] = MappingProxyType(
    {SourceKind.SCENARIO: _scenario_base, SourceKind.LOG: _log_base}
)


def base_settings(source: SourceRef, block_target: BlockTarget) -> RunSettings:
    """A source's own settings, before the sweep changes any."""
    return _BASES[source.kind](source, block_target)


def settings_of(spec: RunSpec) -> RunSettings:
    """The effective settings of a run: the source's, with the run's values applied.

    Raises:
        BadConfigError: a value is out of range.
    """
    base = base_settings(spec.source, spec.block_target)
    return apply_values(base, ((s.name, s.value) for s in spec.settings))


def _prepare_scenario(spec: RunSpec, settings: RunSettings) -> PreparedRun:
    scenario = _scenario(spec.source.location)
    robot = cached_robot(spec.robot)
    inputs = build_inputs(
        scenario, robot, duration_s=settings.duration_s, seed=settings.seed,
        rate_hz=settings.rate_hz, events=settings.events(scenario.events),
    )  # fmt: skip
    return PreparedRun(robot, settings, inputs)


def _prepare_log(spec: RunSpec, settings: RunSettings) -> PreparedRun:
    recording = prepare_log(Path(spec.source.location), cached_robot(spec.robot), settings)
    filled = replace(
        settings,
        seed=recording.inputs.seed,
        rate_hz=recording.inputs.rate_hz,
        duration_s=recording.inputs.window_s[1] - recording.inputs.window_s[0],
    )
    return PreparedRun(cached_robot(spec.robot), filled, recording.inputs, recording.recorded,
                       recording.source_sha256)  # fmt: skip


_PREPARE: Mapping[SourceKind, Callable[[RunSpec, RunSettings], PreparedRun]] = MappingProxyType(
    {SourceKind.SCENARIO: _prepare_scenario, SourceKind.LOG: _prepare_log}
)


def prepare(spec: RunSpec) -> PreparedRun:
    """Resolve a run: load (cached) robot and source, apply its values, build its inputs.

    Raises:
        CoordtoolError: the source cannot be read or a value is out of range.
    """
    settings = settings_of(spec)
    return _PREPARE[spec.source.kind](spec, settings)


def _describe(spec: RunSpec) -> str:
    values = ", ".join(f"{s.name}={s.value:g}" for s in spec.settings)
    return f"run {spec.run_id} ({values or 'no values'})"


def _extremes(law: Uniform | LogUniform | Choice) -> tuple[float | int, ...]:
    """The values that bound a law's draws (all of them for a choice)."""
    match law:
        case Choice(values=values):
            return values
        case Uniform(low=low, high=high) | LogUniform(low=low, high=high):
            return (low, high)
    raise TypeError(law)


def check_plan(plan: SweepPlan, specs: tuple[RunSpec, ...]) -> None:
    """Check every value and every run's settings before anything runs (cheap, no robot).

    Raises:
        BadConfigError: ``SWEEP.toml [grid] tau_b_s = 2.0: expected a value in [0.3, 1.0]``,
            or naming the first run whose combination of values is invalid.
    """
    candidates = [("fixed", s.name, s.value) for s in plan.fixed]
    candidates += [("grid", a.name, v) for a in plan.grid for v in a.values]
    for axis in plan.random:
        candidates += [("random", axis.name, v) for v in _extremes(axis.law)]
    for source in plan.sources:
        swept = {name for _, name, _ in candidates}
        if source.kind is SourceKind.LOG and "duration_s" in swept:
            raise BadConfigError(
                f"{plan.path}: duration_s cannot be set with logs (a log's session is its own)"
            )
        try:
            base = base_settings(source, plan.block_target)
        except CoordtoolError as err:
            raise BadConfigError(
                f"{plan.path}: {source.kind.value} {source.location}: {err}"
            ) from err
        for section, name, value in candidates:
            try:
                apply_value(base, name, value)
            except CoordtoolError as err:
                reason = str(err).split(": ", 1)[-1]
                raise BadConfigError(
                    f"{plan.path} [{section}] {name} = {value:g}: {reason} ({PARAMS[name].doc})"
                ) from err
    for spec in specs:
        try:
            settings = settings_of(spec)
            settings.events(())
        except CoordtoolError as err:
            raise BadConfigError(f"{plan.path}: {_describe(spec)}: {err}") from err
