"""Fixtures for the report tests: real simulate output, and synthetic dirs for bad input."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from .helpers import simulate, write_result_dir


@pytest.fixture(scope="session")
def sim_dirs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Two short real simulations: a straight line and a spaceball run, base blocked."""
    root = tmp_path_factory.mktemp("sim")
    line = simulate(
        root / "straight-line", "--scenario", "straight-line", "--duration", "4",
        "--block", "base:1.5-2.5",
    )  # fmt: skip
    ball = simulate(
        root / "spaceball", "--scenario", "spaceball", "--duration", "4", "--seed", "3",
        "--block", "arm:1.0-1.8",
    )  # fmt: skip
    return line, ball


@pytest.fixture
def synthetic_dir(tmp_path: Path) -> Callable[..., Path]:
    """Factory: ``synthetic_dir(name, **kwargs)`` writes a synthetic result directory."""

    def make(name: str = "synthetic", **kwargs: object) -> Path:
        return write_result_dir(tmp_path / name, **kwargs)  # type: ignore[arg-type]

    return make
