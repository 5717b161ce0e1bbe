"""Fixtures for the report tests: real simulate output, and synthetic dirs for bad input."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from coordtool.bench.report import ReportTiming, measure_report_time

from .helpers import coordtool, coordtool_all, write_result_dir


@pytest.fixture(scope="session")
def sim_dirs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Two short real simulations: a straight line and a spaceball run, base blocked."""
    root = tmp_path_factory.mktemp("sim")
    line, ball = coordtool_all(
        [
            ("simulate", root / "straight-line", "--scenario", "straight-line",
             "--duration", "3", "--block", "base:1.0-1.8"),
            ("simulate", root / "spaceball", "--scenario", "spaceball",
             "--duration", "3", "--seed", "3", "--block", "arm:0.8-1.4"),
        ]
    )  # fmt: skip
    return line, ball


@pytest.fixture(scope="session")
def replay_dir(sim_dirs: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real replay of the straight-line run's log, the traditional robot as recorded.

    Its name needs escaping in HTML.
    """
    log = sim_dirs[0] / "log.mcap"
    topics = ("--joints-topic", "/traditional/joint_states", "--odom-topic", "/traditional/odom")
    out = tmp_path_factory.mktemp("replay") / "replay<&>"
    return coordtool("replay", out, str(log), *topics, "--block", "base:1.0-1.8")


@pytest.fixture(scope="session")
def two_run_page(
    sim_dirs: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, ReportTiming]:
    """The report of both real simulations, written once (and timed) for all tests."""
    page = tmp_path_factory.mktemp("page") / "report.html"
    return page, measure_report_time(list(sim_dirs), html_path=page)


@pytest.fixture
def synthetic_dir(tmp_path: Path) -> Callable[..., Path]:
    """Factory: ``synthetic_dir(name, **kwargs)`` writes a synthetic result directory."""

    def make(name: str = "synthetic", **kwargs: object) -> Path:
        return write_result_dir(tmp_path / name, **kwargs)  # type: ignore[arg-type]

    return make
