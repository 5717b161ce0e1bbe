"""Timing of the report for ``make bench``: how long one report of given runs takes."""

from __future__ import annotations

import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from coordtool.report.page import write_report

__all__ = ["ReportTiming", "measure_report_time"]


@dataclass(frozen=True, slots=True)
class ReportTiming:
    """One timed report.

    Attributes:
        seconds: wall time of ``write_report`` (load, draw, render, write).
        html_bytes: size of the page.
        figure_count: figures on the page.
        runs: number of result directories.
    """

    seconds: float
    html_bytes: int
    figure_count: int
    runs: int


def measure_report_time(directories: Sequence[Path], html_path: Path | None = None) -> ReportTiming:
    """Time writing the report of ``directories`` (e.g. two 30 s simulations).

    Args:
        directories: result directories.
        html_path: where to write the page; a temporary file (removed) by default.

    Returns:
        The timing and page size.
    """
    with tempfile.TemporaryDirectory(prefix="coordtool-bench-") as tmp:
        target = Path(html_path) if html_path is not None else Path(tmp) / "report.html"
        start = time.perf_counter()
        summary = write_report(list(directories), target)
        seconds = time.perf_counter() - start
    return ReportTiming(seconds, summary.html_bytes, summary.figure_count, len(directories))
