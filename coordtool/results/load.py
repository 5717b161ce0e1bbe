"""Load result directories (metrics.json + timeseries.parquet) into validated Runs."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from coordtool.errors import BadResultError
from coordtool.results.metrics_file import read_metrics
from coordtool.results.model import Run
from coordtool.results.schema import METRICS_FILE, METRICS_SCHEMA, TIMESERIES_FILE
from coordtool.results.timeseries_file import read_timeseries

__all__ = ["METRICS_SCHEMA", "load_run", "load_runs"]


def load_runs(directories: Sequence[Path]) -> tuple[Run, ...]:
    """Load several result directories, giving each a short unique label.

    Args:
        directories: result directories of ``coordtool simulate`` or ``coordtool replay``.

    Returns:
        The runs, in the order given.

    Raises:
        BadResultError: if any directory is missing, malformed or inconsistent.
    """
    if not directories:
        raise BadResultError("no result directory given; expected at least one DIR")
    labels = _unique_labels([Path(d) for d in directories])
    return tuple(load_run(Path(d), label) for d, label in zip(directories, labels, strict=True))


def load_run(directory: Path, label: str | None = None) -> Run:
    """Load one result directory and check its two files agree.

    Args:
        directory: a directory holding metrics.json and timeseries.parquet.
        label: name shown on the page; the directory name by default.

    Returns:
        The validated run.

    Raises:
        BadResultError: one line naming the file at fault and what was expected.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise BadResultError(f"{directory}: not a directory; expected a result directory")
    info = read_metrics(directory / METRICS_FILE)
    series = read_timeseries(directory / TIMESERIES_FILE, info)
    return Run(directory=directory, label=label or directory.name, info=info, series=series)


def _unique_labels(directories: list[Path]) -> list[str]:
    """Directory names, extended with parent folders until all are distinct."""
    parts = [d.resolve().parts for d in directories]
    for depth in range(1, max(len(p) for p in parts) + 1):
        labels = ["/".join(p[-depth:]) for p in parts]
        if len(set(labels)) == len(labels):
            return labels
    return [f"{'/'.join(p[-1:])} ({i + 1})" for i, p in enumerate(parts)]
