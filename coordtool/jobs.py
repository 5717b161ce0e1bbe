"""The commands' work as library calls: settings in, a result directory out."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from coordtool.commands import BlockEvent
from coordtool.errors import BadConfigError
from coordtool.kinematics import MobileManipulator
from coordtool.results import RunResult, run, write_result_dir
from coordtool.scenarios import build_inputs, load_scenario

__all__ = ["EventOptions", "SimulateOptions", "load_robot", "resolve_events", "simulate_to_dir"]


@dataclass(frozen=True, slots=True)
class EventOptions:
    """Plant and event options shared by simulate and replay.

    Attributes:
        blocks: ``--block`` texts such as ``base:6.5-8.0``; replace the scenario's events.
        no_events: drop every event.
        ideal: no lag, slip, noise or events.
        rate_hz: control rate override.
        robot: robot TOML, None for the shipped "msu" robot.
    """

    blocks: Sequence[str] = ()
    no_events: bool = False
    ideal: bool = False
    rate_hz: float | None = None
    robot: Path | None = None


@dataclass(frozen=True, slots=True)
class SimulateOptions:
    """`coordtool simulate` options."""

    scenario: str = "straight-line"
    duration_s: float | None = None
    seed: int | None = None
    events: EventOptions = EventOptions()


def load_robot(path: Path | None) -> MobileManipulator:
    """The robot of a TOML file, or the shipped default."""
    return MobileManipulator.default() if path is None else MobileManipulator.load(path)


def resolve_events(
    options: EventOptions, default: tuple[BlockEvent, ...]
) -> tuple[BlockEvent, ...]:
    """The events of a run: --no-events, else --block if given, else the default."""
    if options.no_events and options.blocks:
        raise BadConfigError("--no-events and --block: choose one")
    if options.no_events or options.ideal:
        return ()
    if options.blocks:
        return tuple(BlockEvent.parse(text) for text in options.blocks)
    return default


def simulate_to_dir(
    options: SimulateOptions, out_dir: Path, on_step: Callable[[int], None] | None = None,
    on_total: Callable[[int], None] | None = None,
) -> RunResult:
    """Run both controllers on a scenario and write the result directory.

    Args:
        on_total: told the largest number of steps the run can take (for a progress bar).
        on_step: told each finished step.
    """
    robot = load_robot(options.events.robot)
    scenario = load_scenario(options.scenario)
    ev = options.events
    events = resolve_events(ev, scenario.events)
    inputs = build_inputs(scenario, robot, duration_s=options.duration_s, seed=options.seed,
                          rate_hz=ev.rate_hz, events=events)
    plant = scenario.plant.as_ideal() if ev.ideal else scenario.plant
    if on_total is not None:
        per = inputs.window_s[1] - inputs.window_s[0] + inputs.tail_max_s
        on_total(int(2 * per * inputs.rate_hz) + 2)
    result = run(robot, plant, scenario.controller, inputs, on_step=on_step)
    write_result_dir(result, out_dir)
    return result
