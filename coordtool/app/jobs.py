"""The commands' work as library calls: settings in, a result directory out."""

from __future__ import annotations

import contextlib
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from coordtool.app.flags import OPTION_FLAGS, REPLAY_FLAGS, ROLE_FLAGS
from coordtool.atomic import FolderBusyError, folder_lock
from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.core.run_limits import check_run_size
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.errors import BadConfigError, CoordtoolError, MissingTopicError
from coordtool.logs import BaseFrom, ReadOptions, TimeSource, describe_log, read_recording
from coordtool.logs.digest import log_sha256
from coordtool.replay.base_pose import resolve_base
from coordtool.replay.identify import IdentifiedPlant
from coordtool.replay.inputs import CommandFrame, ReplaySettings, identify_recording, replay_inputs
from coordtool.results.stream import RunSummary, run_to_dir
from coordtool.results.sweep_layout import is_sweep_dir
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.controllers import resolve_controllers
from coordtool.settings.robot import load_robot

if TYPE_CHECKING:
    from coordtool.report.page import ReportSummary

__all__ = [
    "EventOptions",
    "ReplayOptions",
    "ReplayOutcome",
    "SimulateOptions",
    "load_robot",
    "parse_block",
    "replay_to_dir",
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
    """`coordtool simulate` options."""

    scenario: str = "straight-line"
    duration_s: float | None = None
    seed: int | None = None
    events: EventOptions = EventOptions()

    def __post_init__(self) -> None:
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
    scenario = load_scenario(options.scenario)
    ev = options.events
    events = resolve_events(ev, scenario.events)
    inputs = build_inputs(
        scenario,
        robot,
        duration_s=options.duration_s,
        seed=options.seed,
        rate_hz=ev.rate_hz,
        events=events,
    )
    plant = scenario.plant.as_ideal() if ev.ideal else scenario.plant
    if on_total is not None:
        per = inputs.window_s[1] - inputs.window_s[0] + inputs.tail_max_s
        on_total(int(len(controllers) * per * inputs.rate_hz) + len(controllers))
    return run_to_dir(
        robot, plant, scenario.controller, inputs, out_dir, on_step=on_step,
        controllers=controllers,
    )  # fmt: skip


@dataclass(frozen=True, slots=True)
class ReplayOptions:
    """`coordtool replay` options.

    Attributes:
        events: plant and event options, as simulate's.
        identify: fit the plant (lags, turning efficiency, blockages) from the log itself.
        twist_topic, joints_topic, wheels_topic, odom_topic: topic overrides.
        command_frame: frame of the logged twists; scale: factor on them.
        time_source: header stamps or log times.
        seed: seed of the plant's noise.
        joint_map: (log name, URDF name) pairs, over the robot TOML's [joint_map].
        base_from: odometry, /tf or the wheel joints (AUTO: the first the log has).
    """

    events: EventOptions = EventOptions()
    identify: bool = False
    twist_topic: str | None = None
    joints_topic: str | None = None
    wheels_topic: str | None = None
    odom_topic: str | None = None
    command_frame: CommandFrame = CommandFrame.AUTO
    scale: float = 1.0
    time_source: TimeSource = TimeSource.HEADER
    seed: int = 0
    joint_map: tuple[tuple[str, str], ...] = ()
    base_from: BaseFrom = BaseFrom.AUTO

    def __post_init__(self) -> None:
        _check("--scale", self.scale, _positive(self.scale), "a positive number")
        _check("--seed", self.seed, self.seed >= 0, "a non-negative integer")


@dataclass(frozen=True, slots=True)
class ReplayOutcome:
    """A finished replay: the result written, what was identified, what was assumed."""

    result: RunSummary
    identified: IdentifiedPlant | None
    notes: tuple[str, ...]


def replay_to_dir(
    options: ReplayOptions,
    log_path: Path,
    out_dir: Path,
    on_step: Callable[[int], None] | None = None,
    on_total: Callable[[int], None] | None = None,
) -> ReplayOutcome:
    """Rerun the controllers on a recorded session and write the result directory.

    The log must hold the commands and the arm joints or the base pose (the other then
    starts at the robot's home posture or the world origin). The plant is PlantSettings'
    defaults; --ideal: no lag, slip or noise; --identify: fitted from the log, and its
    blockages become the events unless --block or --no-events is given. Times of --block
    are the recording's, from its earliest kept message. metrics.json's source is the log
    path, source_sha256 the SHA-256 of the file (of a ROS 2 folder's .db3/.mcap files,
    concatenated in name order).

    Raises:
        BadLogError, MissingTopicError: the log is unreadable or lacks what replay needs.
    """
    with writing(out_dir):
        return _replay(options, log_path, out_dir, on_step, on_total)


def _replay(
    options: ReplayOptions,
    log_path: Path,
    out_dir: Path,
    on_step: Callable[[int], None] | None,
    on_total: Callable[[int], None] | None,
) -> ReplayOutcome:
    controllers = resolve_controllers(options.events.controllers, "--controllers")
    robot = load_robot(options.events.robot)
    ev = options.events
    read = ReadOptions.for_robot(
        robot,
        twist_topic=options.twist_topic,
        joints_topic=options.joints_topic,
        wheels_topic=options.wheels_topic,
        odom_topic=options.odom_topic,
        time_source=options.time_source,
        joint_map=options.joint_map,
        base_from=options.base_from,
        labels=ROLE_FLAGS,
        option_labels=OPTION_FLAGS,
    )
    plant, control = PlantSettings(), ControllerSettings()
    recording = read_recording(log_path, read)
    recording = resolve_base(
        recording,
        robot,
        options.base_from,
        plant.turning_efficiency,
        dict(OPTION_FLAGS)["base_from"],
    )
    if recording.arm is None and recording.base is None:  # no robot to start from
        missing = "; ".join(describe_log(log_path, read).missing)
        raise MissingTopicError(
            f"{recording.path}: cannot replay, it holds no measured state of the robot: {missing}"
        )
    settings = ReplaySettings(
        options.command_frame,
        options.scale,
        100.0 if ev.rate_hz is None else ev.rate_hz,
        options.seed,
        labels=REPLAY_FLAGS,
    )
    identified = identify_recording(recording, robot) if options.identify and not ev.ideal else None
    default_events = () if identified is None else identified.blocks
    if identified is not None:
        plant = identified.apply(plant)
    replay = replay_inputs(recording, robot, settings, resolve_events(ev, default_events))
    window = replay.inputs.window_s
    check_run_size(window[1] - window[0], replay.inputs.rate_hz, f"{log_path} at --rate")
    plant = plant.as_ideal() if ev.ideal else plant
    if on_total is not None:
        inputs = replay.inputs
        per = inputs.window_s[1] - inputs.window_s[0] + inputs.tail_max_s
        on_total(int(len(controllers) * per * inputs.rate_hz) + len(controllers))
    result = run_to_dir(
        robot,
        plant,
        control,
        replay.inputs,
        out_dir,
        on_step=on_step,
        recorded=partial(replay.stream_recorded, robot, control),
        source_sha256=log_sha256(log_path),
        controllers=controllers,
    )
    return ReplayOutcome(result, identified, replay.notes)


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
