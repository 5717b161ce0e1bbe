"""Shared look of the report figures: fixed margins, event shading, decimated lines.

The controllers' titles and colours are core.control's (title_of, colours).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from coordtool.report.decimate import minmax_decimate
from coordtool.results.model import BlockInterval

__all__ = [
    "MAX_POINTS",
    "draw_series",
    "mark_window",
    "new_figure",
    "shade_events",
]

MAX_POINTS = 3000
"""Most points drawn per line; longer series are min/max decimated."""

_EVENT_COLORS = {"base": "#ff7f0e", "arm": "#9467bd"}


def new_figure(
    width_in: float,
    height_in: float,
    *,
    left_in: float = 0.85,
    right_in: float = 0.25,
    top_in: float = 0.35,
    bottom_in: float = 0.5,
    hspace: float = 0.25,
    wspace: float = 0.25,
) -> Figure:
    """A fresh figure (object API, no pyplot state) with fixed margins in inches.

    Fixed margins instead of a layout engine: the figures have known contents, and
    skipping the layout pass halves the drawing time.
    """
    fig = Figure(figsize=(width_in, height_in))
    fig.set_facecolor("white")
    fig.subplots_adjust(
        left=left_in / width_in,
        right=1 - right_in / width_in,
        top=1 - top_in / height_in,
        bottom=bottom_in / height_in,
        hspace=hspace,
        wspace=wspace,
    )
    return fig


def draw_series(
    ax: Axes,
    t: np.ndarray,
    y: np.ndarray,
    *,
    color: str,
    lw: float = 1.0,
    ls: str = "-",
    label: str | None = None,
    alpha: float = 1.0,
    max_points: int = MAX_POINTS,
) -> None:
    """Plot y over t, min/max decimated so that peaks survive.

    Args:
        ax: target axes.
        t: (N,) times.
        y: (N,) values; all-NaN series are not drawn.
        color: line colour.
        lw: line width.
        ls: line style.
        label: legend entry.
        alpha: opacity.
        max_points: most points to draw.
    """
    if y.size == 0 or not np.any(np.isfinite(y)):
        return
    td, yd = minmax_decimate(t, y, max_points)
    ax.plot(td, yd, color=color, lw=lw, ls=ls, label=label, alpha=alpha)


def shade_events(
    ax: Axes, events: Sequence[BlockInterval], t_end: float, *, label: bool = True
) -> None:
    """Shade blocking intervals up to ``t_end``; label them "base blocked" etc. at the top."""
    for ev in events:
        if ev.start_s >= t_end:
            continue
        end = min(ev.end_s, t_end)
        color = _EVENT_COLORS.get(ev.target, "#7f7f7f")
        ax.axvspan(ev.start_s, end, color=color, alpha=0.15, lw=0, zorder=0)
        if label:
            ax.text(
                (ev.start_s + end) / 2,
                0.97,
                f"{ev.target} blocked",
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="top",
                fontsize=7,
                color=color,
            )


def mark_window(ax: Axes, window_s: tuple[float, float]) -> None:
    """Dotted line where the operator's commands end."""
    ax.axvline(window_s[1], color="#555555", lw=0.8, ls=":", zorder=1)
