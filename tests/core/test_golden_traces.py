"""The closed loop's traces equal those recorded at c034059 (issue 12's limit default).

The restructuring of issue 11 (12ef710) kept every trace of 5655a09 to 1e-12; c034059 made
k_limit = 1.0 the default and regenerated this file (with k_limit = 0 the traces are 5655a09's).

They are compared to ATOL, not to the last bit: on another machine (an AVX-512 AMD EPYC,
2026-12-24) the first command of two spaceball seeds differed by 1e-17 from the file's, in
a library below coordtool (not numpy's SIMD paths, OpenBLAS's kernel or the Eigen version:
each was switched and changed nothing), and the closed loop grew it to 3.2e-11 over the 60
s. Straight-line stays equal to the bit. Any change of the math moves rows by far more than
ATOL; comparisons on one machine (compiled against Python, streamed against held) stay at
1e-12.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coordtool.app.jobs import EventOptions, SimulateOptions, simulate_to_dir
from coordtool.app.replay_job import ReplayOptions, replay_to_dir

GOLDEN = Path(__file__).parents[1] / "data" / "golden" / "traces.npz"
SAMPLE_LOG = Path(__file__).parents[2] / "sample_logs" / "spaceball.mcap"
CASES = [f"{sc}-{seed}" for sc in ("straight-line", "spaceball") for seed in range(5)]

ATOL = 1e-9  # 30x the largest difference between machines seen (3.2e-11)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def golden():
    """Every 25th row (and the last) of each controller's trace, by case, from commit c034059."""
    with np.load(GOLDEN) as data:
        return {key: data[key] for key in data.files}


def _check(frame: pd.DataFrame, case: str, golden: dict[str, np.ndarray]) -> None:
    columns = list(golden["columns"])
    assert list(frame.columns[1:]) == columns
    controllers = {key.split("/")[1] for key in golden if key.startswith(f"{case}/")}
    assert set(frame["controller"].unique()) == controllers
    for name in controllers:
        rows = frame[frame["controller"] == name].drop(columns="controller").to_numpy(float)
        assert len(rows) == int(golden[f"{case}/{name}/rows"][0]), name
        expected = golden[f"{case}/{name}/values"]
        got = rows[golden[f"{case}/{name}/index"]]
        np.testing.assert_allclose(got, expected, rtol=0, atol=ATOL, err_msg=f"{case} {name}")


@pytest.mark.parametrize("case", CASES)
def test_scenario_traces_unchanged(case, golden, tmp_path):
    scenario, seed = case.rsplit("-", 1)
    simulate_to_dir(SimulateOptions(scenario=scenario, seed=int(seed)), tmp_path / "out")
    _check(pd.read_parquet(tmp_path / "out" / "timeseries.parquet"), case, golden)


def test_sample_log_replay_unchanged(golden, tmp_path):
    replay_to_dir(ReplayOptions(events=EventOptions()), SAMPLE_LOG, tmp_path / "out")
    _check(pd.read_parquet(tmp_path / "out" / "timeseries.parquet"), "replay", golden)
