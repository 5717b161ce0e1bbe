"""Metric-versus-parameter figures of a sweep (matplotlib object API, no pyplot)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from coordtool.core.control import colours
from coordtool.sweep.params import PARAMS
from coordtool.sweep.summary import SweepSummary, metric_curve

__all__ = [
    "FIGURE_METRICS",
    "SweepFigure",
    "distribution_figure",
    "metric_figure",
    "sweep_figures",
]

FIGURE_METRICS = ("pos_rms_m", "contour_rms_m")
"""Metrics drawn against every varied parameter."""

_SCALE = {"_m": (1e3, "mm"), "_rad": (180 / np.pi, "deg"), "_s": (1.0, "s")}
_SPREAD_PARAMS = ("seed",)  # varied to give spread, never an x axis


@dataclass(frozen=True, slots=True)
class SweepFigure:
    """A figure with the words the page shows beside it."""

    key: str
    title: str
    caption: str
    figure: Figure


def _unit(metric: str) -> tuple[float, str]:
    return next(((f, u) for suffix, (f, u) in _SCALE.items() if metric.endswith(suffix)),
                (1.0, ""))  # fmt: skip


def _label(metric: str) -> str:
    _, unit = _unit(metric)
    base = metric.rsplit("_", 1)[0] if unit else metric
    return f"{base} [{unit}]" if unit else base


def metric_figure(summary: SweepSummary, param: str, metric: str = "pos_rms_m") -> Figure:
    """A metric of every controller against one parameter.

    Each controller: its mean at each level (line), the min-max over the runs at that
    level (band: spread over seeds and the other varied parameters), every run (dots).

    Args:
        summary: the loaded sweep.
        param: the x-axis parameter, e.g. ``tau_b_s``.
        metric: a metrics.json name, e.g. ``pos_rms_m``.
    """
    factor, _ = _unit(metric)
    fig = Figure(figsize=(6.4, 3.6))
    fig.set_facecolor("white")
    fig.subplots_adjust(left=0.13, right=0.97, top=0.9, bottom=0.15)
    ax = fig.add_subplot()
    binned = False
    colour = colours(summary.controllers)  # the report's, so both pages read alike
    for name in summary.controllers:
        curve = metric_curve(summary, param, metric, name)
        binned = binned or curve.binned
        color = colour[name]
        ax.fill_between(curve.x, curve.low * factor, curve.high * factor, color=color,
                        alpha=0.18, lw=0)  # fmt: skip
        ax.plot(curve.x, curve.mean * factor, color=color, lw=1.6, marker="o", ms=3.5,
                label=name)  # fmt: skip
        ax.scatter(curve.points_x, curve.points_y * factor, color=color, s=7, alpha=0.45,
                   lw=0)  # fmt: skip
    ax.set_xlabel(f"{param}: {PARAMS[param].doc}" + (" (binned)" if binned else ""))
    ax.set_ylabel(_label(metric))
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8, frameon=False)
    ax.set_title(f"{metric} against {param}", fontsize=10)
    return fig


def distribution_figure(summary: SweepSummary, metric: str = "pos_rms_m") -> Figure:
    """Every finished run's metric, one column of dots per controller, with its median."""
    factor, _ = _unit(metric)
    fig = Figure(figsize=(4.8, 3.4))
    fig.set_facecolor("white")
    fig.subplots_adjust(left=0.16, right=0.96, top=0.9, bottom=0.12)
    ax = fig.add_subplot()
    rng = np.random.default_rng(0)  # fixed jitter: the same page every time
    colour = colours(summary.controllers)
    for i, name in enumerate(summary.controllers):
        values = summary.rows.loc[summary.rows["controller"] == name, metric].dropna()
        y = values.to_numpy(float) * factor
        ax.scatter(i + rng.uniform(-0.18, 0.18, y.size), y, color=colour[name], s=9,
                   alpha=0.5, lw=0)  # fmt: skip
        if y.size:
            ax.hlines(np.median(y), i - 0.3, i + 0.3, color=colour[name], lw=2)
    ax.set_xticks(range(len(summary.controllers)), summary.controllers)
    ax.set_xlim(-0.6, len(summary.controllers) - 0.4)
    ax.set_ylabel(_label(metric))
    ax.set_ylim(bottom=0)
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_title(f"{metric} of every run (bar: median)", fontsize=10)
    return fig


def sweep_figures(summary: SweepSummary) -> tuple[SweepFigure, ...]:
    """The figures of a sweep page: the distribution, then each metric against each
    varied parameter (seeds only give the spread)."""
    out = [
        SweepFigure(
            "distribution",
            "Position error over all runs",
            "RMS end-effector position error of every finished run, per controller.",
            distribution_figure(summary),
        )
    ]
    for param in summary.varied:
        if param in _SPREAD_PARAMS:
            continue
        for metric in FIGURE_METRICS:
            out.append(
                SweepFigure(
                    f"{metric}-vs-{param}",
                    f"{metric} against {param}",
                    f"Mean {metric} of each controller at each {param} (line), min-max "
                    "over the runs there (band: seeds and every other varied parameter), "
                    "every run (dots).",
                    metric_figure(summary, param, metric),
                )
            )
    return tuple(out)
