"""The base pose a replay uses: the log's odometry or /tf, or integrated from its wheel joints."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from coordtool.core.kinematics import MobileManipulator
from coordtool.core.odometry import integrate_wheels
from coordtool.errors import MissingTopicError
from coordtool.logs import DEFAULT_BASE_FRAME, BaseFrom, BasePoseSeries, Recording

__all__ = ["WHEEL_FRAME", "resolve_base", "wheel_odometry"]

WHEEL_FRAME = "odom (wheel odometry)"


def wheel_odometry(
    rec: Recording, robot: MobileManipulator, turning_efficiency: float
) -> BasePoseSeries | None:
    """The base pose integrated from the recording's wheel angles, from the origin.

    A "skid-steer" base (robot TOML [base] model) turns by turning_efficiency times what
    its wheels say; a "differential" one as they say.
    """
    wheels = rec.wheels
    if wheels is None or wheels.t_s.size < 2:
        return None
    eta = turning_efficiency if robot.config.base.model == "skid-steer" else 1.0
    pose = integrate_wheels(wheels.q, robot.wheel_radius, robot.track_width, eta)
    dt = np.diff(wheels.t_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.hypot(*np.diff(pose[:, :2], axis=0).T) / dt
        w = np.diff(pose[:, 2]) / dt
    v, w = np.append(np.nan_to_num(v), 0.0), np.append(np.nan_to_num(w), 0.0)
    x, y, theta = (pose[:, i].copy() for i in range(3))
    frames = WHEEL_FRAME, DEFAULT_BASE_FRAME
    return BasePoseSeries(wheels.topic, *frames, wheels.t_s, x, y, theta, v, w)


def _lack(rec: Recording, what: str) -> str:
    """The recording's last note on what (e.g. "wheel joints"), or a plain phrase.

    The last: the notes on what a topic lacks follow those on the topic chosen.
    """
    found = [n for n in rec.notes if n.startswith(f"{what}:")]
    return found[-1] if found else f"{what}: none in the log"


def resolve_base(
    rec: Recording,
    robot: MobileManipulator,
    base_from: BaseFrom,
    turning_efficiency: float,
    label: str = "base_from",
) -> Recording:
    """The recording with the base pose ``base_from`` asks for.

    AUTO keeps the log's odometry or /tf pose and integrates the wheels when there is
    neither; WHEELS always integrates them; ODOM and TF need what they name. ``label``
    names that choice in messages (e.g. the command line's --base-from).

    Raises:
        MissingTopicError: the chosen source is not in the log (naming what is).
    """
    if base_from in (BaseFrom.ODOM, BaseFrom.TF) and rec.base is None:
        raise MissingTopicError(f"{rec.path}: {label} {base_from.value}: {_lack(rec, 'base pose')}")
    if base_from is not BaseFrom.WHEELS and (
        rec.base is not None or base_from is not BaseFrom.AUTO
    ):
        return rec
    base = wheel_odometry(rec, robot, turning_efficiency)
    if base is None or rec.wheels is None:
        if base_from is BaseFrom.WHEELS:
            raise MissingTopicError(f"{rec.path}: {label} wheels: {_lack(rec, 'wheel joints')}")
        return rec
    eta = turning_efficiency if robot.config.base.model == "skid-steer" else 1.0
    why = f"chosen with {label} wheels" if base_from is BaseFrom.WHEELS else "no odometry or /tf"
    note = (
        f"base pose: integrated from the wheel joints {', '.join(rec.wheels.names)} on "
        f"{base.topic} ({robot.config.base.model} base, turning efficiency {eta:g}), "
        f"from the origin; {why}"
    )
    return replace(rec, base=base, notes=(*rec.notes, note))
