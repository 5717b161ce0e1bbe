"""Cross-run figure: every run's position and yaw errors overlaid, per controller."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure

from coordtool.core.control import display_order, title_of
from coordtool.report.style import MAX_POINTS, draw_series, new_figure
from coordtool.results.model import Run

__all__ = ["comparison_error_figure", "run_color"]

_RUN_COLORS = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
)


def run_color(index: int) -> str:
    """Colour of the index-th run in cross-run figures."""
    return _RUN_COLORS[index % len(_RUN_COLORS)]


def comparison_error_figure(runs: Sequence[Run]) -> Figure:
    """Position (left) and yaw (right) errors of all runs overlaid, one row per controller.

    Rows share their scales, so the controllers' rows compare directly.
    """
    names = display_order(n for r in runs for n in r.controllers)
    fig = new_figure(11.0, 2.6 * len(names) + 0.5, hspace=0.3, wspace=0.22)
    axes = fig.subplots(len(names), 2, sharex=True, sharey="col", squeeze=False)
    points = max(600, MAX_POINTS // max(1, len(runs)))
    for row, name in zip(axes, names, strict=True):
        pos_ax, yaw_ax = row
        for i, run in enumerate(runs):
            s = run.series_of(name)
            if s is None:
                continue
            color = run_color(i)
            draw_series(pos_ax, s.t, s.e_pos, color=color, label=run.label, max_points=points)
            draw_series(yaw_ax, s.t, s.e_yaw, color=color, label=run.label, max_points=points)
            for ev in run.info.events:
                for ax in row:
                    ax.axvspan(ev.start_s, ev.end_s, color=run_color(i), alpha=0.07, lw=0)
        pos_ax.set_ylabel("position error [m]")
        yaw_ax.set_ylabel("yaw error [rad]")
        pos_ax.set_title(title_of(name), loc="left", fontsize=10)
        for ax in row:
            ax.grid(alpha=0.3)
    for col in (0, 1):
        axes[-1, col].set_xlabel("time [s]")
    axes[0, 0].legend(loc="upper right", fontsize=7)
    return fig
