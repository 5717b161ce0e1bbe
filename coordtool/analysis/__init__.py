"""Analysis of runs: metrics and the end-effector's progress along the desired path."""

from coordtool.analysis.contour import PathTracker
from coordtool.analysis.metrics import ControllerMetrics, controller_metrics

__all__ = ["ControllerMetrics", "PathTracker", "controller_metrics"]
