"""Controllers of the mobile manipulator, by name."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from coordtool.core.control.base import Controller, ControlOutput
from coordtool.core.control.compensated import CompensatedController
from coordtool.core.control.names import (
    BASELINE,
    COMPENSATED,
    DEFAULT_CONTROLLERS,
    PALETTE,
    PERCEPTIVE,
    RECORDED,
    TRADITIONAL,
    colours,
    compared,
    title_of,
)
from coordtool.core.control.perceptive import PerceptiveController
from coordtool.core.control.plan import MotionPlan
from coordtool.core.control.traditional import TraditionalController, task_space_command
from coordtool.errors import BadConfigError

__all__ = [
    "BASELINE",
    "COMPENSATED",
    "CONTROLLERS",
    "DEFAULT_CONTROLLERS",
    "PALETTE",
    "PERCEPTIVE",
    "RECORDED",
    "TRADITIONAL",
    "CompensatedController",
    "ControlOutput",
    "Controller",
    "MotionPlan",
    "NamedController",
    "PerceptiveController",
    "TraditionalController",
    "colours",
    "compared",
    "display_order",
    "named",
    "task_space_command",
    "title_of",
]

CONTROLLERS: Mapping[str, type[Controller]] = MappingProxyType(
    {
        TRADITIONAL: TraditionalController,
        PERCEPTIVE: PerceptiveController,
        COMPENSATED: CompensatedController,
    }
)
"""The built-in controllers by name, in display order."""


@dataclass(frozen=True, slots=True)
class NamedController:
    """A controller to run: the name its results carry and the class that runs it.

    A built-in's name is its key in CONTROLLERS; settings.controllers finds plug-ins.
    """

    name: str
    cls: type[Controller]


def named(controller: str | NamedController) -> NamedController:
    """A NamedController as it is, or the built-in controller of a name.

    Raises:
        BadConfigError: no built-in has that name.
    """
    if isinstance(controller, NamedController):
        return controller
    try:
        return NamedController(controller, CONTROLLERS[controller])
    except KeyError as err:
        raise BadConfigError(
            f"controller {controller!r}: unknown; expected one of {', '.join(CONTROLLERS)}"
        ) from err


def display_order(names: Iterable[str]) -> tuple[str, ...]:
    """Names in display order: the built-ins in CONTROLLERS' order, then the others as
    given (plug-ins keep the order they were named in), RECORDED last."""

    def key(name: str) -> tuple[int, int]:
        if name in CONTROLLERS:
            return (0, list(CONTROLLERS).index(name))
        return (2, 0) if name == RECORDED else (1, 0)

    return tuple(sorted(dict.fromkeys(names), key=key))
