"""`coordtool replay` as a library call: a log in, a result directory out."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from coordtool.app.flags import OPTION_FLAGS, REPLAY_FLAGS, ROLE_FLAGS
from coordtool.app.jobs import (
    EventOptions,
    _check,
    _positive,
    resolve_events,
    writing,
)
from coordtool.core.control import NamedController
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.run_limits import check_run_size
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.errors import MissingTopicError
from coordtool.logs import (
    BaseFrom,
    ReadOptions,
    Recording,
    TimeSource,
    describe_log,
    read_recording,
)
from coordtool.logs.digest import log_sha256
from coordtool.logs.run_topics import DEFAULT_TF_RATE_HZ, check_tf_rate
from coordtool.logs.streamed import open_recording
from coordtool.replay.base_pose import resolve_base
from coordtool.replay.identify import IdentifiedPlant, identify_recording
from coordtool.replay.inputs import (
    CommandFrame,
    ReplayInputs,
    ReplaySettings,
    replay_inputs,
)
from coordtool.replay.streamed import needs_whole, streamed_inputs
from coordtool.results.stream import RunSummary, run_to_dir
from coordtool.settings.controllers import resolve_controllers
from coordtool.settings.robot import load_robot

__all__ = ["ReplayOptions", "ReplayOutcome", "replay_to_dir"]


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
        base_frame: the base's child frame in /tf (logs.ReadOptions.base_frame); None:
            base_link.
        tf_rate_hz: the most /tf messages a second per controller in log.mcap.
    """

    events: EventOptions = EventOptions()  # noqa: RUF009 (frozen, as in app.jobs)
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
    base_frame: str | None = None
    tf_rate_hz: float = DEFAULT_TF_RATE_HZ

    def __post_init__(self) -> None:
        check_tf_rate(self.tf_rate_hz)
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


@dataclass(frozen=True, slots=True)
class _Job:
    """What every stage of one replay takes: the options, files, callbacks and robot."""

    options: ReplayOptions
    log_path: Path
    out_dir: Path
    on_step: Callable[[int], None] | None
    on_total: Callable[[int], None] | None
    controllers: Sequence[NamedController]
    robot: MobileManipulator


def _replay(
    options: ReplayOptions,
    log_path: Path,
    out_dir: Path,
    on_step: Callable[[int], None] | None,
    on_total: Callable[[int], None] | None,
) -> ReplayOutcome:
    controllers = resolve_controllers(options.events.controllers, "--controllers")
    robot = load_robot(options.events.robot)
    job = _Job(options, log_path, out_dir, on_step, on_total, controllers, robot)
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
        base_frame=options.base_frame,
        labels=ROLE_FLAGS,
        option_labels=OPTION_FLAGS,
    )
    settings = ReplaySettings(
        options.command_frame,
        options.scale,
        100.0 if ev.rate_hz is None else ev.rate_hz,
        options.seed,
        base_frame=read.tf_base_frame,
        labels=REPLAY_FLAGS,
    )
    # identification and the base pose from the wheels take every sample at once: the
    # log is read whole, not spilled to files first
    if (options.identify and not ev.ideal) or options.base_from is BaseFrom.WHEELS:
        return _replay_whole(job, read_recording(log_path, read), read, settings)
    # the rows' folder beside out_dir: if this run is killed, the next run of out_dir
    # removes it (writing's folder_lock)
    with open_recording(log_path, read, beside=out_dir) as streamed:
        if not needs_whole(streamed, robot, settings):
            replay = streamed_inputs(streamed, robot, settings, resolve_events(ev, ()))
            del streamed  # its commands: the run needs replay's command stream only
            return _run(job, replay, PlantSettings(), ControllerSettings(), None)
        recording = streamed.load()
    return _replay_whole(job, recording, read, settings)


def _replay_whole(
    job: _Job, recording: Recording, read: ReadOptions, settings: ReplaySettings
) -> ReplayOutcome:
    """The replay of a Recording held whole (identification, the base from the wheels)."""
    options, robot = job.options, job.robot
    ev = options.events
    plant, control = PlantSettings(), ControllerSettings()
    recording = resolve_base(
        recording,
        robot,
        options.base_from,
        plant.turning_efficiency,
        dict(OPTION_FLAGS)["base_from"],
    )
    if recording.arm is None and recording.base is None:  # no robot to start from
        missing = "; ".join(describe_log(job.log_path, read).missing)
        raise MissingTopicError(
            f"{recording.path}: cannot replay, it holds no measured state of the robot: {missing}"
        )
    identified = identify_recording(recording, robot) if options.identify and not ev.ideal else None
    default_events = () if identified is None else identified.blocks
    if identified is not None:
        plant = identified.apply(plant)
    replay = replay_inputs(recording, robot, settings, resolve_events(ev, default_events))
    del recording
    return _run(job, replay, plant, control, identified)


def _run(
    job: _Job,
    replay: ReplayInputs,
    plant: PlantSettings,
    control: ControllerSettings,
    identified: IdentifiedPlant | None,
) -> ReplayOutcome:
    """The controllers and the recorded entry on the replay's inputs, into job.out_dir."""
    inputs, n = replay.inputs, len(job.controllers)
    window = inputs.window_s
    check_run_size(window[1] - window[0], inputs.rate_hz, f"{job.log_path} at --rate")
    plant = plant.as_ideal() if job.options.events.ideal else plant
    if job.on_total is not None:
        per = window[1] - window[0] + inputs.tail_max_s
        job.on_total(int(n * per * inputs.rate_hz) + n)
    result = run_to_dir(
        job.robot,
        plant,
        control,
        inputs,
        job.out_dir,
        on_step=job.on_step,
        recorded=partial(replay.stream_recorded, job.robot, control),
        source_sha256=log_sha256(job.log_path),
        controllers=job.controllers,
        tf_rate_hz=job.options.tf_rate_hz,
    )
    return ReplayOutcome(result, identified, replay.notes)
