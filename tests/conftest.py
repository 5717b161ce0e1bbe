"""Shared fixtures: the default robot, built once."""

from __future__ import annotations

import pytest

from coordtool.core.kinematics import MobileManipulator
from coordtool.settings.robot import load_robot


@pytest.fixture(scope="session")
def robot() -> MobileManipulator:
    return load_robot()
