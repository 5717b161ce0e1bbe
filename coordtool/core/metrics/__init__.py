"""Error metrics of a run (RMS and max over the operator's session, command peaks, completion)."""

from coordtool.core.metrics.accumulator import MetricsAccumulator, controller_metrics
from coordtool.core.metrics.limits import AT_LIMIT_FRACTION, limit_time_s, manipulability_min
from coordtool.core.metrics.model import (
    LIMIT_METRICS,
    METRIC_NAMES,
    METRIC_REFERENCES,
    ControllerMetrics,
)
from coordtool.core.metrics.reference import (
    ReferenceRows,
    TimeReference,
    TimeReferenceStream,
    time_errors,
    time_reference,
)

__all__ = [
    "AT_LIMIT_FRACTION",
    "LIMIT_METRICS",
    "METRIC_NAMES",
    "METRIC_REFERENCES",
    "ControllerMetrics",
    "MetricsAccumulator",
    "ReferenceRows",
    "TimeReference",
    "TimeReferenceStream",
    "controller_metrics",
    "limit_time_s",
    "manipulability_min",
    "time_errors",
    "time_reference",
]
