"""Controllers of the mobile manipulator, by name."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from coordtool.control.base import Controller, ControlOutput, Measurement
from coordtool.control.perceptive import PerceptiveController
from coordtool.control.plan import MotionPlan
from coordtool.control.traditional import TraditionalController, task_space_command

__all__ = [
    "CONTROLLERS",
    "ControlOutput",
    "Controller",
    "Measurement",
    "MotionPlan",
    "PerceptiveController",
    "TraditionalController",
    "task_space_command",
]

CONTROLLERS: Mapping[str, type[Controller]] = MappingProxyType(
    {"traditional": TraditionalController, "perceptive": PerceptiveController}
)
