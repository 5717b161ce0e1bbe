"""Fixtures for the logs tests: a small run built from the real kinematics, written as MCAP."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from coordtool.core.commands import CommandStream
from coordtool.core.kinematics import MobileManipulator
from coordtool.logs.mcap_writer import write_trace_log
from tests.logs.logdata import make_commands, make_timeseries, traces_from_frame


@pytest.fixture(scope="session")
def run_data(robot: MobileManipulator) -> tuple[pd.DataFrame, CommandStream]:
    return make_timeseries(robot), make_commands()


@pytest.fixture(scope="session")
def run_log(tmp_path_factory: pytest.TempPathFactory, robot, run_data) -> Path:
    """A coordtool run log written by write_trace_log."""
    path = tmp_path_factory.mktemp("run") / "log.mcap"
    timeseries, commands = run_data
    return write_trace_log(path, robot, traces_from_frame(timeseries, robot.n_joints), commands)
