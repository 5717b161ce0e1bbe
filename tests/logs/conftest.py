"""Fixtures for the logs tests: a small run built from the real kinematics, written as MCAP."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest

from coordtool.app.cli import main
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


@dataclass(frozen=True)
class CliResult:
    """Exit status and output of one `coordtool` call."""

    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch):
    """Run the real coordtool main() in this process, as `coordtool ARGS` would."""

    def run(*args: str | Path) -> CliResult:
        monkeypatch.setattr(sys, "argv", ["coordtool", *(str(a) for a in args)])
        monkeypatch.setenv("COLUMNS", "200")
        code: int | str | None = 0
        try:
            main()
        except SystemExit as exit_:
            code = exit_.code
        out = capsys.readouterr()
        return CliResult(int(code or 0), out.out, out.err)

    return run


def run_subprocess(*args: str | Path) -> CliResult:
    """`coordtool ARGS` in a fresh interpreter: proves there is no traceback end to end."""
    code = "from coordtool.app.cli import main; main()"
    cmd = [sys.executable, "-c", code, *(str(a) for a in args)]
    env = {"COLUMNS": "200", "PATH": "/usr/bin:/bin"}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env, check=False)
    return CliResult(done.returncode, done.stdout, done.stderr)
