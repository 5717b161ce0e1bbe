"""Controllers of the mobile manipulator, by name."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from coordtool.core.control.base import Controller, ControlOutput
from coordtool.core.control.perceptive import PerceptiveController
from coordtool.core.control.plan import MotionPlan
from coordtool.core.control.traditional import TraditionalController, task_space_command

__all__ = [
    "CONTROLLERS",
    "ControlOutput",
    "Controller",
    "MotionPlan",
    "PerceptiveController",
    "TraditionalController",
    "task_space_command",
]

CONTROLLERS: Mapping[str, type[Controller]] = MappingProxyType(
    {"traditional": TraditionalController, "perceptive": PerceptiveController}
)
