"""Logs as sweep sources: a recorded session -> the inputs of one sweep run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from coordtool.core.commands import BlockEvent
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import SimInputs
from coordtool.core.trace import ControllerTrace
from coordtool.errors import CoordtoolError
from coordtool.sweep.cache import StampedCache
from coordtool.sweep.params import RunSettings

__all__ = ["DEFAULT_LOG_RATE_HZ", "Recording", "prepare_log"]

DEFAULT_LOG_RATE_HZ = 100.0
"""Control rate of a replayed log when the sweep does not set rate_hz (as `coordtool replay`)."""


@dataclass(frozen=True, slots=True)
class Recording:
    """The inputs a log gives a run, and what the robot itself did."""

    inputs: SimInputs
    recorded: ControllerTrace | None
    source_sha256: str | None


def _read_log(key: tuple[Path, MobileManipulator]) -> tuple[object, str]:
    """A log read (and its digest), for the runs of that log to share."""
    from coordtool.logs import ReadOptions, read_recording  # lazy: heavy, logs only
    from coordtool.logs.digest import log_sha256

    path, robot = key
    return read_recording(path, ReadOptions.for_robot(robot)), log_sha256(path)


def _log_files(key: tuple[Path, MobileManipulator], value: object) -> tuple[str, ...]:
    return (str(key[0]),)


_LOGS: StampedCache[tuple[Path, MobileManipulator], tuple[object, str]] = StampedCache(
    _read_log, _log_files, 4
)


def prepare_log(path: Path, robot: MobileManipulator, settings: RunSettings) -> Recording:
    """The closed-loop inputs of a log, as `coordtool replay` builds them, with the sweep's
    seed, rate and swept obstacle (in the recording's time) applied.

    Raises:
        CoordtoolError: the log cannot be read or replayed, or duration_s is swept (a log's
            session is its own).
    """
    try:
        from coordtool.replay.inputs import ReplaySettings, replay_inputs
    except ImportError as err:
        raise CoordtoolError(f"{path}: replaying logs needs coordtool.replay ({err})") from err
    if settings.duration_s is not None:
        raise CoordtoolError(f"{path}: duration_s cannot be set for a log (its session is its own)")
    recording, digest = _LOGS.get((path, robot))
    rate = DEFAULT_LOG_RATE_HZ if settings.rate_hz is None else settings.rate_hz
    replay_settings = ReplaySettings(rate_hz=rate, seed=settings.seed or 0)
    events: tuple[BlockEvent, ...] = settings.events(())
    replay = replay_inputs(recording, robot, replay_settings, events)  # type: ignore[arg-type]
    recorded = replay.recorded(robot, settings.controller)
    return Recording(replay.inputs, recorded, digest)
