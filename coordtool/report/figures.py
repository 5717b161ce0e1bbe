"""The five per-run figures (object-oriented matplotlib, no pyplot)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from coordtool.core.control import BASELINE, colours, title_of
from coordtool.report.decimate import path_decimate
from coordtool.report.style import MAX_POINTS, draw_series, mark_window, new_figure, shade_events
from coordtool.results.model import ControllerSeries, Run

__all__ = [
    "commands_figure",
    "contour_lag_figure",
    "error_figure",
    "progress_figure",
    "topdown_figure",
]

_POS_COLOR = "#1f4e9c"
_YAW_COLOR = "#c8511b"


def error_figure(run: Run) -> Figure:
    """Position and yaw error over time, one block per controller, same scales (Figs. 4-5).

    The controllers in the run's order (the baseline first), a recorded run (if any)
    last; blocking intervals are shaded and labelled.
    """
    series = run.series
    colour = colours(run.controllers)
    fig = new_figure(9.0, 3.0 * len(series) + 0.2, left_in=1.0, top_in=0.3, hspace=0.28)
    outer = fig.add_gridspec(len(series), 1)
    blocks = [outer[i].subgridspec(2, 1, hspace=0.12) for i in range(len(series))]
    pos_axes: list[Axes] = []
    yaw_axes: list[Axes] = []
    for block, s in zip(blocks, series, strict=True):
        # Share scales before drawing, so that autoscaling covers every controller.
        first = pos_axes[0] if pos_axes else None
        pos_ax = fig.add_subplot(block[0], sharex=first, sharey=first)
        yaw_ax = fig.add_subplot(
            block[1], sharex=first or pos_ax, sharey=yaw_axes[0] if yaw_axes else None
        )
        pos_ax.set_title(title_of(s.name), loc="left", fontsize=10, color=colour[s.name])
        for ax in (pos_ax, yaw_ax):
            shade_events(ax, run.info.events, run.t_end_s, label=ax is pos_ax)
            mark_window(ax, run.info.window_s)
            ax.grid(alpha=0.3)
        draw_series(pos_ax, s.t, s.e_pos, color=_POS_COLOR, lw=1.1)
        draw_series(yaw_ax, s.t, s.e_yaw, color=_YAW_COLOR, lw=1.1)
        pos_ax.set_ylabel("position\nerror [m]")
        yaw_ax.set_ylabel("yaw\nerror [rad]")
        pos_axes.append(pos_ax)
        yaw_axes.append(yaw_ax)
    for ax in [*pos_axes, *yaw_axes[:-1]]:
        ax.tick_params(labelbottom=False)
    yaw_axes[-1].set_xlabel("time [s]")
    return fig


def progress_figure(run: Run) -> Figure | None:
    """s*, s_b and s_a of each controller that has them, with the operator's progress s_d.

    Returns:
        The figure (one panel per such controller, on the same scales), or None when no
        controller of the run has progress references to draw.
    """
    series = [s for s in run.series if np.any(np.isfinite(s.s_star))]
    if not series:
        return None
    colour = colours(run.controllers)
    fig = new_figure(9.0, 3.2 * len(series) + 0.2, hspace=0.3)
    axes = fig.subplots(len(series), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, s in zip(axes, series, strict=True):
        shade_events(ax, run.info.events, run.t_end_s)
        mark_window(ax, run.info.window_s)
        draw_series(ax, s.t, s.s_star, color=colour[s.name], lw=3.0, alpha=0.45,
                    label="$s^*$ = min($s_b$, $s_a$)")  # fmt: skip
        draw_series(ax, s.t, s.s_d, color="#000000", lw=1.0, ls=":", label="operator $s_d$")
        # s_b, s_a in greys: the controller's own colour is s*'s, whatever it is
        draw_series(ax, s.t, s.s_b, color="#555555", lw=1.1, label="$s_b$ (base)")
        draw_series(ax, s.t, s.s_a, color="#999999", lw=1.1, ls="--", label="$s_a$ (arm)")
        ax.set_ylabel("progress s [m]")
        ax.set_title(title_of(s.name), loc="left", fontsize=10, color=colour[s.name])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return fig


def topdown_figure(run: Run) -> Figure:
    """Top-down view: desired end-effector path, actual end-effector and base paths.

    Left the whole scene to scale (base and end-effector), right the end-effector paths
    stretched to fill the panel, so that small deviations from the desired path show.
    """
    fig = new_figure(11.0, 5.2, left_in=0.8, wspace=0.18)
    scene, close = fig.subplots(1, 2)
    ref = _desired_source(run.series)
    xd, yd = _path(ref.x_d, ref.y_d)
    for ax in (scene, close):
        ax.plot(xd, yd, color="#000000", lw=4.0, alpha=0.18, label="desired end-effector path")
    colour = colours(run.controllers)
    for s in run.series:
        color = colour[s.name]
        ex, ey = _path(s.x, s.y)
        bx, by = _path(s.base_x, s.base_y)
        for ax in (scene, close):
            ax.plot(ex, ey, color=color, lw=1.3, label=f"{s.name} end-effector")
            _ends(ax, ex, ey, color)
        scene.plot(bx, by, color=color, lw=1.0, ls="--", alpha=0.8, label=f"{s.name} base")
        _ends(scene, bx, by, color)
    scene.set_aspect("equal", adjustable="datalim")
    close.xaxis.set_major_locator(MaxNLocator(6))
    titles = ((scene, "Top-down view (○ start, ■ end)"), (close, "End-effector, not to scale"))
    for ax, title in titles:
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
        ax.set_title(title, loc="left", fontsize=10)
    scene.set_ylabel("y [m]")
    scene.legend(loc="best", fontsize=7)
    return fig


def commands_figure(run: Run) -> Figure:
    """Commanded wheel and joint speeds (pre-saturation) of each controller, with limits."""
    series = [
        s for s in run.series if np.any(np.isfinite(s.u_wheel)) or np.any(np.isfinite(s.u_joint))
    ]
    series = series or list(run.series[:1])
    colour = colours(run.controllers)
    fig = new_figure(10.0, 2.3 * len(series) + 0.5, left_in=0.8, hspace=0.35, wspace=0.22)
    axes = fig.subplots(len(series), 2, sharex=True, sharey="col", squeeze=False)
    wheel_limit = run.info.robot.wheel_speed_limit_rad_s
    joint_limits = sorted(set(run.info.robot.joint_velocity_limit_rad_s))
    for row, s in zip(axes, series, strict=True):
        wheel_ax, joint_ax = row
        for ax in row:
            shade_events(ax, run.info.events, run.t_end_s, label=False)
            mark_window(ax, run.info.window_s)
            ax.grid(alpha=0.3)
        for k, name in enumerate(("u_l", "u_r")):
            draw_series(
                wheel_ax, s.t, s.u_wheel[:, k], lw=0.9, color=("#1f77b4", "#d62728")[k], label=name
            )
        _limits(wheel_ax, [wheel_limit])
        for k in range(s.u_joint.shape[1]):
            draw_series(
                joint_ax,
                s.t,
                s.u_joint[:, k],
                max_points=MAX_POINTS // 3,
                lw=0.8,
                color=_joint_color(k),
                label=f"u_{k + 1}",
            )
        _limits(joint_ax, joint_limits)
        wheel_ax.set_ylabel("wheels [rad/s]")
        joint_ax.set_ylabel("joints [rad/s]")
        wheel_ax.set_title(title_of(s.name), loc="left", fontsize=10, color=colour[s.name])
    for col in (0, 1):
        axes[-1, col].set_xlabel("time [s]")
    axes[0, 0].legend(loc="upper right", fontsize=7, ncols=3)
    axes[0, 1].legend(loc="upper right", fontsize=6, ncols=4)
    return fig


def contour_lag_figure(run: Run) -> Figure:
    """Contour error (distance to the desired path) and lag of every controller."""
    fig = new_figure(9.0, 5.0, hspace=0.12)
    contour_ax, lag_ax = fig.subplots(2, 1, sharex=True)
    for ax in (contour_ax, lag_ax):
        shade_events(ax, run.info.events, run.t_end_s)
        mark_window(ax, run.info.window_s)
        ax.grid(alpha=0.3)
    colour = colours(run.controllers)
    for s in run.series:
        color, label = colour[s.name], title_of(s.name)
        draw_series(contour_ax, s.t, s.e_contour, color=color, lw=1.1, label=label)
        draw_series(lag_ax, s.t, s.lag, color=color, lw=1.1, label=label)
    contour_ax.set_ylabel("contour error [m]")
    lag_ax.set_ylabel("lag [s]")
    lag_ax.set_xlabel("time [s]")
    contour_ax.legend(loc="upper right", fontsize=8)
    return fig


def _desired_source(series: Sequence[ControllerSeries]) -> ControllerSeries:
    """The series whose reference covers the desired path: the baseline's time-based one."""
    return next((s for s in series if s.name == BASELINE), series[0])


def _path(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return path_decimate(x, y, MAX_POINTS)


def _ends(ax: Axes, x: np.ndarray, y: np.ndarray, color: str) -> None:
    finite = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    if finite.size:
        ax.plot(x[finite[0]], y[finite[0]], "o", color=color, ms=5, mfc="white")
        ax.plot(x[finite[-1]], y[finite[-1]], "s", color=color, ms=5)


def _limits(ax: Axes, limits: Sequence[float]) -> None:
    """Dashed lines at +-limit; the first one carries the legend entry "limit"."""
    label: str | None = "limit"
    for lim in limits:
        if np.isfinite(lim) and lim > 0:
            for sign in (1.0, -1.0):
                ax.axhline(
                    sign * lim, color="#000000", lw=0.9, ls="--", alpha=0.7, zorder=1, label=label
                )
                label = None


def _joint_color(k: int) -> str:
    palette = ("#440154", "#443983", "#31688e", "#21918c", "#35b779", "#90d743", "#e8b800")
    return palette[k % len(palette)]
