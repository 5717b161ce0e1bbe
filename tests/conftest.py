"""Shared fixtures (the default robot, built once) and the property tests' profile."""

from __future__ import annotations

import os
import signal

import pytest
from hypothesis import settings

from coordtool.core.kinematics import MobileManipulator
from coordtool.settings.robot import load_robot

# The suite draws the same examples on every run, so a red run can be rerun and is not
# luck; HYPOTHESIS_PROFILE=explore draws new ones each time (and keeps what failed).
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# A shell running the tests in the background (`make test &`) ignores SIGINT and every
# child inherits that, so a coordtool the tests start and interrupt would not see Ctrl-C.
# A handled SIGINT here is the default again in each child (exec resets handlers).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def robot() -> MobileManipulator:
    return load_robot()
