"""The flags simulate, replay and info share, declared once, and what they become."""

from __future__ import annotations

from collections.abc import Callable
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TypeVar

import typer

from coordtool.app.console import progress_hooks
from coordtool.app.flags import OPTION_FLAGS, ROLE_FLAGS
from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.errors import BadConfigError
from coordtool.logs.run_topics import MIN_TF_RATE_HZ

if TYPE_CHECKING:
    from coordtool.app.jobs import EventOptions
    from coordtool.core.kinematics import MobileManipulator
    from coordtool.logs import ReadOptions

__all__ = [
    "BaseFromOpt",
    "BlocksOpt",
    "ControllersOpt",
    "IdealOpt",
    "JointMapOpt",
    "JointsTopicOpt",
    "LogArg",
    "NoEventsOpt",
    "OdomTopicOpt",
    "OutOpt",
    "RateOpt",
    "RobotOpt",
    "TfRateOpt",
    "TwistTopicOpt",
    "WheelsTopicOpt",
    "choice",
    "event_options",
    "read_options",
    "with_progress",
]

E = TypeVar("E", bound=StrEnum)
T = TypeVar("T")
StepHook = Callable[[int], None]

LogArg = Annotated[Path, typer.Argument(help="An .mcap file, a ROS 1 .bag or a ROS 2 bag folder.")]
OutOpt = Annotated[Path, typer.Option("--out", help="Result directory to write.")]
ControllersOpt = Annotated[
    str | None,
    typer.Option(
        help="Controllers to run, comma-separated: built-in names, entry points (group "
        "coordtool.controllers) or module:Class (docs/controllers.md). Default: "
        + ",".join(DEFAULT_CONTROLLERS)
        + "."
    ),
]
BlocksOpt = Annotated[
    list[str] | None,
    typer.Option(
        help="Obstacle TARGET:START-END (replay: in the log's time), e.g. base:6.5-8.0 "
        "(repeatable)."
    ),
]
NoEventsOpt = Annotated[bool, typer.Option("--no-events", help="No obstacles.")]
IdealOpt = Annotated[bool, typer.Option("--ideal", help="No lag, slip, noise or events.")]
RateOpt = Annotated[
    float | None, typer.Option(help="Control rate [Hz] (default: the scenario's; replay: 100).")
]
TfRateOpt = Annotated[
    float,
    typer.Option(
        "--tf-rate",
        help=f"Most /tf messages a second per controller in the log [Hz], at least "
        f"{MIN_TF_RATE_HZ:g}; at or above the control rate: every step but those at a "
        "repeated time.",
    ),
]
RobotOpt = Annotated[Path | None, typer.Option(help="Robot TOML (default: the shipped msu robot).")]
TwistTopicOpt = Annotated[str | None, typer.Option(help="Spaceball topic.")]
JointsTopicOpt = Annotated[str | None, typer.Option(help="JointState topic.")]
WheelsTopicOpt = Annotated[
    str | None, typer.Option(help="JointState topic of the wheels, if not the joints one.")
]
OdomTopicOpt = Annotated[str | None, typer.Option(help="Odometry (or /tf) topic.")]
JointMapOpt = Annotated[
    list[str] | None,
    typer.Option(help="Joint LOG_NAME=URDF_NAME for a log naming joints otherwise (repeatable)."),
]
BaseFromOpt = Annotated[
    str, typer.Option(help="Base pose from: auto, odom, tf or wheels (integrated).")
]
BaseFrameOpt = Annotated[
    str | None,
    typer.Option(
        help="The base's child frame in /tf (default base_link), e.g. perceptive/base_link "
        "in coordtool's own logs."
    ),
]


def with_progress(job: Callable[[StepHook | None, StepHook | None], T]) -> T:
    """job(on_step, on_total) under a progress bar on a terminal, job(None, None) otherwise."""
    bar, on_step, on_total = progress_hooks()
    if bar is None:
        return job(None, None)
    with bar:
        return job(on_step, on_total)


def event_options(
    controllers: str | None,
    block: list[str] | None,
    no_events: bool,
    ideal: bool,
    rate: float | None,
    robot: Path | None,
) -> EventOptions:
    """The options simulate and replay share, from their flags."""
    from coordtool.app.jobs import EventOptions
    from coordtool.settings.controllers import parse_controller_list

    return EventOptions(
        controllers=DEFAULT_CONTROLLERS
        if controllers is None
        else parse_controller_list(controllers, "--controllers"),
        blocks=tuple(block or ()),
        no_events=no_events,
        ideal=ideal,
        rate_hz=rate,
        robot=robot,
    )


def read_options(
    robot: MobileManipulator,
    twist_topic: str | None,
    joints_topic: str | None,
    wheels_topic: str | None,
    odom_topic: str | None,
    joint_map: list[str] | None,
    base_from: str,
    base_frame: str | None,
) -> ReadOptions:
    """How info reads a log, from its flags (replay builds its ReadOptions in replay_job)."""
    from coordtool.logs import BaseFrom, ReadOptions
    from coordtool.logs.jointnames import parse_joint_map

    return ReadOptions.for_robot(
        robot,
        labels=ROLE_FLAGS,
        option_labels=OPTION_FLAGS,
        twist_topic=twist_topic,
        joints_topic=joints_topic,
        wheels_topic=wheels_topic,
        odom_topic=odom_topic,
        joint_map=parse_joint_map(joint_map or ()),
        base_from=choice("--base-from", base_from, BaseFrom),
        base_frame=base_frame,
    )


def choice(flag: str, value: str, choices: type[E]) -> E:
    """The member of a StrEnum named by a flag's value (one line naming the flag otherwise)."""
    known = {c.value: c for c in choices}
    if value not in known:
        raise BadConfigError(f"{flag} {value!r}: expected one of {', '.join(known)}")
    return known[value]
