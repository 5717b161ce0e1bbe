"""sweep.parquet -> a typed summary: what varied, what failed, metric curves and statistics."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from coordtool.results.sweep_layout import is_sweep_dir
from coordtool.sweep.rows import METRIC_COLUMNS, PARAM_COLUMNS, RunStatus
from coordtool.sweep.store import read_sweep_table

__all__ = [
    "ControllerStats",
    "FailedRun",
    "MetricCurve",
    "SweepSummary",
    "controller_stats",
    "is_sweep_dir",
    "load_sweep",
    "metric_curve",
]

MAX_LEVELS = 12
"""A parameter with more distinct values than this (random draws) is binned."""
BINS = 8


@dataclass(frozen=True, slots=True)
class FailedRun:
    """A run that did not finish, and why."""

    run_id: str
    source: str
    error: str


@dataclass(frozen=True, slots=True)
class SweepSummary:
    """A loaded sweep directory.

    Attributes:
        directory: the sweep directory.
        rows: the rows of finished runs (one per run and controller), as in sweep.parquet.
        runs: runs recorded (finished or failed); ok_runs: of those, finished.
        failed: the failed runs with their errors.
        controllers: controller names, in the order of the rows.
        varied: parameters that take more than one value among finished runs.
        sources: the scenarios or logs swept.
    """

    directory: Path
    rows: pd.DataFrame
    runs: int
    ok_runs: int
    failed: tuple[FailedRun, ...]
    controllers: tuple[str, ...]
    varied: tuple[str, ...]
    sources: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class MetricCurve:
    """One controller's metric against one parameter, with its spread.

    Attributes:
        x: parameter levels (bin medians when binned).
        mean, low, high: mean, minimum and maximum of the metric at each level (the
            spread over seeds and every other varied parameter).
        count: runs at each level.
        points_x, points_y: every run's value.
        binned: whether x are bins of a continuous parameter.
    """

    param: str
    metric: str
    controller: str
    x: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    count: np.ndarray
    points_x: np.ndarray
    points_y: np.ndarray
    binned: bool


@dataclass(frozen=True, slots=True)
class ControllerStats:
    """A metric of one controller over every finished run."""

    controller: str
    metric: str
    mean: float
    median: float
    max: float
    runs: int


def load_sweep(directory: Path) -> SweepSummary:
    """Load a sweep directory (sweep.parquet and any parts an interrupted sweep left).

    Raises:
        BadResultError: no sweep rows, or a malformed file.
    """
    directory = Path(directory)
    frame = read_sweep_table(directory).to_pandas()
    ok = frame[frame["status"] == RunStatus.OK.value].reset_index(drop=True)
    bad = frame[frame["status"] != RunStatus.OK.value]
    failed = tuple(
        FailedRun(str(r.run_id), str(r.source), str(r.error)) for r in bad.itertuples(index=False)
    )
    varied = tuple(p for p in PARAM_COLUMNS if ok[p].dropna().nunique() > 1)
    return SweepSummary(
        directory=directory,
        rows=ok,
        runs=int(frame["run_id"].nunique()),
        ok_runs=int(ok["run_id"].nunique()),
        failed=failed,
        controllers=tuple(dict.fromkeys(ok["controller"].astype(str))),
        varied=varied,
        sources=tuple(dict.fromkeys(frame["source"].astype(str))),
    )


def _levels(values: pd.Series) -> tuple[pd.Series, bool]:
    """Group keys of a parameter: its values, or quantile bins when there are many."""
    if values.nunique() <= MAX_LEVELS:
        return values, False
    bins = pd.qcut(values, q=BINS, duplicates="drop")
    return values.groupby(bins, observed=True).transform("median"), True


def metric_curve(summary: SweepSummary, param: str, metric: str, controller: str) -> MetricCurve:
    """A controller's metric against a parameter (mean and min-max at each level).

    Raises:
        KeyError: unknown parameter, metric or controller.
    """
    if param not in PARAM_COLUMNS or metric not in METRIC_COLUMNS:
        raise KeyError(f"{param!r} / {metric!r}: not a sweep parameter / metric")
    rows = summary.rows[summary.rows["controller"] == controller][[param, metric]].dropna()
    if rows.empty:
        raise KeyError(f"{controller!r}: no finished rows")
    keys, binned = _levels(rows[param])
    stats = rows[metric].groupby(keys.to_numpy()).agg(["mean", "min", "max", "size"])
    return MetricCurve(
        param=param,
        metric=metric,
        controller=controller,
        x=stats.index.to_numpy(float),
        mean=stats["mean"].to_numpy(float),
        low=stats["min"].to_numpy(float),
        high=stats["max"].to_numpy(float),
        count=stats["size"].to_numpy(int),
        points_x=rows[param].to_numpy(float),
        points_y=rows[metric].to_numpy(float),
        binned=binned,
    )


def controller_stats(summary: SweepSummary, metric: str) -> tuple[ControllerStats, ...]:
    """Mean, median and maximum of a metric over all finished runs, per controller."""
    out = []
    for name in summary.controllers:
        values = summary.rows.loc[summary.rows["controller"] == name, metric].dropna()
        if values.empty:
            continue
        out.append(ControllerStats(name, metric, float(values.mean()), float(values.median()),
                                   float(values.max()), int(values.size)))  # fmt: skip
    return tuple(out)
