"""The HTML report: result directories -> figures (matplotlib OO API) -> one page."""

from __future__ import annotations

from coordtool.report.decimate import minmax_decimate, path_decimate
from coordtool.report.page import RenderedPage, ReportSummary, build_page, write_report
from coordtool.results.load import METRICS_SCHEMA, load_run, load_runs
from coordtool.results.model import ControllerMetrics, ControllerSeries, Run, RunInfo

__all__ = [
    "METRICS_SCHEMA",
    "ControllerMetrics",
    "ControllerSeries",
    "RenderedPage",
    "ReportSummary",
    "Run",
    "RunInfo",
    "build_page",
    "load_run",
    "load_runs",
    "minmax_decimate",
    "path_decimate",
    "write_report",
]
