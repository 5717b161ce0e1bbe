"""Fixtures of the sweep tests: a plan writer and a shared two-worker local cluster."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pandas as pd
import pytest
from dask.distributed import Client, LocalCluster

from coordtool.sweep import SweepRow, expand, load_plan, rows_to_table, run_one
from coordtool.sweep.engine import local_cluster
from tests.sweep.sweep_helpers import BAD_Q_SCENARIO, SMALL_PLAN, frame_without_timing


@pytest.fixture
def write_plan(tmp_path: Path) -> Callable[..., Path]:
    """Factory: ``write_plan(text)`` writes SWEEP.toml (and bad-q.toml beside it)."""
    (tmp_path / "bad-q.toml").write_text(BAD_Q_SCENARIO)

    def write(text: str, name: str = "SWEEP.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture(scope="session")
def small_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """SMALL_PLAN written once (fixed paths, hence fixed run ids for the whole session)."""
    root = tmp_path_factory.mktemp("plans")
    (root / "bad-q.toml").write_text(BAD_Q_SCENARIO)
    path = root / "SWEEP.toml"
    path.write_text(SMALL_PLAN)
    return path


@pytest.fixture(scope="session")
def direct_rows(small_plan: Path) -> tuple[SweepRow, ...]:
    """The rows of SMALL_PLAN run one by one in the test process (computed once)."""
    return tuple(row for spec in expand(load_plan(small_plan)) for row in run_one(spec))


@pytest.fixture(scope="session")
def expected_rows(direct_rows: tuple[SweepRow, ...]) -> pd.DataFrame:
    """``direct_rows`` as a frame comparable with a sweep directory's."""
    return frame_without_timing(rows_to_table(direct_rows))


@pytest.fixture(scope="session")
def cluster() -> Iterator[LocalCluster]:
    """A local cluster of two worker processes, one thread each."""
    with local_cluster(2) as c:
        yield c


@pytest.fixture(scope="session")
def client(cluster: LocalCluster) -> Iterator[Client]:
    with Client(cluster) as c:
        yield c
