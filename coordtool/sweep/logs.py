"""Logs as sweep sources: a recorded session -> the inputs of one sweep run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from coordtool.errors import CoordtoolError
from coordtool.kinematics import MobileManipulator
from coordtool.sim import SimInputs
from coordtool.sweep.params import RunSettings
from coordtool.trace import ControllerTrace

__all__ = ["Recording", "prepare_log"]


@dataclass(frozen=True, slots=True)
class Recording:
    """The inputs a log gives a run, and what the robot itself did."""

    inputs: SimInputs
    recorded: ControllerTrace | None
    source_sha256: str | None


def prepare_log(path: Path, robot: MobileManipulator, settings: RunSettings) -> Recording:
    """The closed-loop inputs of a log, with the sweep's seed, rate and obstacle applied.

    Raises:
        CoordtoolError: the log cannot be replayed.
    """
    raise CoordtoolError(
        f"{path}: replaying logs in a sweep needs `coordtool replay`, which this version lacks"
    )
