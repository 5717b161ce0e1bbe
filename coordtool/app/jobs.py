"""The commands' work as library calls: settings in, a result directory out."""

from __future__ import annotations

import contextlib
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from coordtool.app.flags import RUN_SIZE_FLAGS, SCENARIO_FLAG
from coordtool.atomic import FolderBusyError, folder_lock
from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.core.run_limits import check_run_size
from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.logs.run_topics import DEFAULT_TF_RATE_HZ, check_tf_rate
from coordtool.results.stream import RunSummary, run_to_dir
from coordtool.results.sweep_layout import is_sweep_dir
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.controllers import resolve_controllers
from coordtool.settings.robot import load_robot

if TYPE_CHECKING:
    from coordtool.report.page import ReportSummary

__all__ = [
    "EventOptions",
    "SimulateOptions",
    "load_robot",
    "parse_block",
    "report_to_file",
    "resolve_events",
    "simulate_to_dir",
    "writing",
]


def _check(flag: str, value: float | None, ok: bool, expected: str) -> None:
    """One flag's value against its rule (None: not given)."""
    if value is not None and not ok:
        raise BadConfigError(f"{flag} {value}: expected {expected}")


def _positive(value: float | None) -> bool:
    return value is None or (math.isfinite(value) and value > 0)


@dataclass(frozen=True, slots=True)
class EventOptions:
    """Controller, plant and event options shared by simulate and replay.

    Attributes:
        controllers: the controllers to run, in order: built-in names, entry points or
            module:Class (settings.controllers.resolve_controller).
        blocks: ``--block`` texts such as ``base:6.5-8.0``; replace the scenario's events.
        no_events: drop every event.
        ideal: no lag, slip, noise or events.
        rate_hz: control rate override.
        robot: robot TOML, None for the shipped "msu" robot.
    """

    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    blocks: Sequence[str] = ()
    no_events: bool = False
    ideal: bool = False
    rate_hz: float | None = None
    robot: Path | None = None

    def __post_init__(self) -> None:
        _check("--rate", self.rate_hz, _positive(self.rate_hz), "a positive number of Hz")
        if self.rate_hz is not None:
            check_run_size(1.0, self.rate_hz, "--rate")


@dataclass(frozen=True, slots=True)
class SimulateOptions:
    """`coordtool simulate` options.

    Attributes:
        tf_rate_hz: the most /tf messages a second per controller in log.mcap.
    """

    scenario: str = "straight-line"
    duration_s: float | None = None
    seed: int | None = None
    events: EventOptions = EventOptions()
    tf_rate_hz: float = DEFAULT_TF_RATE_HZ

    def __post_init__(self) -> None:
        check_tf_rate(self.tf_rate_hz)
        d = self.duration_s
        _check("--duration", d, _positive(d), "a positive number of seconds")
        if d is not None:
            check_run_size(d, 1.0, "--duration")
        _check("--seed", self.seed, (self.seed or 0) >= 0, "a non-negative integer")


_NUMBER = r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*"
_SPAN = re.compile(f"{_NUMBER}-{_NUMBER}")  # START-END, each a number such as 1e-3


def parse_block(text: str) -> BlockEvent:
    """Parse a ``--block`` text: ``base:6.5-8.0`` or ``arm:T0-T1``.

    Raises:
        BadConfigError: naming the flag and the text.
    """
    target, sep, span = text.partition(":")
    targets = ", ".join(t.value for t in BlockTarget)
    if not sep or "-" not in span:
        raise BadConfigError(f"--block {text!r}: expected TARGET:START-END, e.g. base:6.5-8.0")
    try:
        kind = BlockTarget(target)
    except ValueError as err:
        raise BadConfigError(
            f"--block {text!r}: unknown target {target!r}; expected one of {targets}"
        ) from err
    match = _SPAN.fullmatch(span.strip())
    if match is None:
        raise BadConfigError(f"--block {text!r}: START and END must be numbers, e.g. base:6.5-8.0")
    t0, t1 = float(match[1]), float(match[2])
    return BlockEvent(kind, t0, t1)


def resolve_events(
    options: EventOptions, default: tuple[BlockEvent, ...]
) -> tuple[BlockEvent, ...]:
    """The events of a run: --no-events, else --block if given, else the default."""
    if options.no_events and options.blocks:
        raise BadConfigError("--no-events and --block: choose one")
    if options.no_events or options.ideal:
        return ()
    if options.blocks:
        return tuple(parse_block(text) for text in options.blocks)
    return default


@contextlib.contextmanager
def writing(out_dir: Path, flag: str = "--out") -> Iterator[None]:
    """Hold the lock of a result directory for a whole job: a second writer fails at once.

    Two commands into one --out would otherwise both run and one result be lost; the
    second gets one line naming the first's pid before any work (coordtool.atomic).

    Raises:
        CoordtoolError: another process is writing out_dir, or its lock cannot be made.
    """
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(folder_lock(out_dir))
        except FolderBusyError as err:
            raise CoordtoolError(
                f"{flag} {out_dir}: {err.strerror}; wait for it to end or choose another {flag}"
            ) from err
        except OSError as err:
            raise CoordtoolError(f"{flag} {out_dir}: cannot write ({err.strerror or err})") from err
        yield


def simulate_to_dir(
    options: SimulateOptions,
    out_dir: Path,
    on_step: Callable[[int], None] | None = None,
    on_total: Callable[[int], None] | None = None,
) -> RunSummary:
    """Run the controllers on a scenario and write the result directory (streamed).

    Args:
        on_total: told the largest number of steps the run can take (for a progress bar).
        on_step: told each finished step.
    """
    with writing(out_dir):
        return _simulate(options, out_dir, on_step, on_total)


def _simulate(
    options: SimulateOptions,
    out_dir: Path,
    on_step: Callable[[int], None] | None,
    on_total: Callable[[int], None] | None,
) -> RunSummary:
    controllers = resolve_controllers(options.events.controllers, "--controllers")
    robot = load_robot(options.events.robot)
    scenario = load_scenario(options.scenario, SCENARIO_FLAG)
    ev = options.events
    events = resolve_events(ev, scenario.events)
    inputs = build_inputs(
        scenario,
        robot,
        duration_s=options.duration_s,
        seed=options.seed,
        rate_hz=ev.rate_hz,
        events=events,
        overrides_label=RUN_SIZE_FLAGS,
    )
    plant = scenario.plant.as_ideal() if ev.ideal else scenario.plant
    if on_total is not None:
        per = inputs.window_s[1] - inputs.window_s[0] + inputs.tail_max_s
        on_total(int(len(controllers) * per * inputs.rate_hz) + len(controllers))
    return run_to_dir(
        robot, plant, scenario.controller, inputs, out_dir, on_step=on_step,
        controllers=controllers, tf_rate_hz=options.tf_rate_hz,
    )  # fmt: skip


def report_to_file(
    directories: Sequence[Path], html_path: Path, png_dir: Path | None = None
) -> ReportSummary:
    """The HTML report of result directories, or the page of one sweep directory.

    Raises:
        BadResultError: bad or inconsistent input, or an output path that cannot be used.
    """
    if len(directories) == 1 and is_sweep_dir(directories[0]):
        from coordtool.sweep.page import write_sweep_report  # Dask is imported for sweeps only

        return write_sweep_report(Path(directories[0]), Path(html_path), png_dir)
    from coordtool.report.page import write_report  # matplotlib is imported for reports only

    return write_report(directories, html_path, png_dir)
