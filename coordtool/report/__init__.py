"""The HTML report: result directories -> figures (matplotlib OO API) -> one page."""

from __future__ import annotations

from coordtool.report.bench import ReportTiming, measure_report_time
from coordtool.report.decimate import minmax_decimate, path_decimate
from coordtool.report.load import METRICS_SCHEMA, load_run, load_runs
from coordtool.report.model import ControllerMetrics, ControllerSeries, Run, RunInfo
from coordtool.report.page import RenderedPage, ReportSummary, build_page, write_report

__all__ = [
    "METRICS_SCHEMA",
    "ControllerMetrics",
    "ControllerSeries",
    "RenderedPage",
    "ReportSummary",
    "ReportTiming",
    "Run",
    "RunInfo",
    "build_page",
    "load_run",
    "load_runs",
    "measure_report_time",
    "minmax_decimate",
    "path_decimate",
    "write_report",
]
