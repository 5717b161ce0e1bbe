"""Shared fixtures: the default robot, built once."""

from __future__ import annotations

import pytest

from coordtool.kinematics import MobileManipulator


@pytest.fixture(scope="session")
def robot() -> MobileManipulator:
    return MobileManipulator.default()
