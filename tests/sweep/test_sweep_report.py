"""A sweep directory -> typed summary, metric-versus-parameter figures, `coordtool report` page."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from coordtool.app.jobs import report_to_file
from coordtool.errors import BadResultError
from coordtool.sweep import (
    SweepRow,
    SweepStore,
    is_sweep_dir,
    load_sweep,
    metric_curve,
    metric_figure,
)


@pytest.fixture
def sweep_dir(tmp_path: Path, direct_rows: tuple[SweepRow, ...]) -> Path:
    """SMALL_PLAN's rows stored as an interrupted sweep would leave them: parts, no compaction."""
    store = SweepStore(tmp_path / "sweep")
    store.append(direct_rows[:6])  # a run's rows always go into one part
    store.append(direct_rows[6:])
    return store.out_dir


def test_summary_of_a_sweep(sweep_dir: Path):
    assert is_sweep_dir(sweep_dir) and not is_sweep_dir(sweep_dir.parent)
    summary = load_sweep(sweep_dir)
    assert (summary.runs, summary.ok_runs, len(summary.failed)) == (16, 8, 8)
    assert summary.controllers == ("perceptive", "traditional")
    assert set(summary.varied) == {"tau_b_s", "seed", "block_start_s"}
    assert all("the robot has 7 joints" in f.error for f in summary.failed)
    rows = summary.rows
    for name in summary.controllers:
        curve = metric_curve(summary, "tau_b_s", "pos_rms_m", name)
        mine = rows[rows["controller"] == name].groupby("tau_b_s")["pos_rms_m"]
        np.testing.assert_array_equal(curve.x, [0.3, 0.9])
        np.testing.assert_array_equal(curve.count, [4, 4])
        np.testing.assert_allclose(curve.mean, mine.mean().to_numpy())
        np.testing.assert_allclose(curve.low, mine.min().to_numpy())
        np.testing.assert_allclose(curve.high, mine.max().to_numpy())
        assert np.all(curve.low < curve.high) and not curve.binned  # seeds give a spread


def test_metric_figure_draws_both_controllers(sweep_dir: Path):
    fig = metric_figure(load_sweep(sweep_dir), "tau_b_s", "pos_rms_m")
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.get_lines()] == ["perceptive", "traditional"]
    assert len(ax.collections) == 4  # a band and the dots per controller
    assert ax.get_ylabel() == "pos_rms [mm]" and ax.get_xlabel().startswith("tau_b_s")


def test_report_of_a_sweep_dir(sweep_dir: Path, tmp_path: Path):
    summary = report_to_file([sweep_dir], tmp_path / "sweep.html")
    html = summary.html_path.read_text()
    assert summary.figure_count == 5 and summary.png_paths == ()
    for text in ("pos_rms_m against tau_b_s", "contour_rms_m against block_start_s",
                 "Failed runs", "the robot has 7 joints", "lower pos_rms_m in"):  # fmt: skip
        assert text in html
    assert html.count("<svg") == 5


def test_report_of_an_empty_dir_is_an_error(tmp_path: Path):
    (tmp_path / "empty" / ".sweep-parts").mkdir(parents=True)
    with pytest.raises(BadResultError, match=r"no sweep\.parquet"):
        load_sweep(tmp_path / "empty")
