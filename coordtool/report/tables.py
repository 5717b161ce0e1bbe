"""Metrics tables with the better value of each row marked, and the run facts list."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from coordtool.core.control import BASELINE, compared, title_of
from coordtool.report.context import Cell, Table, TableRow
from coordtool.results.model import ControllerMetrics, Run

__all__ = [
    "METRIC_ROWS",
    "MetricRow",
    "comparison_table",
    "headline",
    "limit_warnings",
    "metrics_table",
    "run_facts",
]


@dataclass(frozen=True, slots=True)
class MetricRow:
    """How one metric is shown: label, unit, which way is better, and its formatting.

    Attributes:
        key: attribute of coordtool.core.metrics.ControllerMetrics.
        label: row label.
        unit: unit shown beside the label.
        better: "lower", "higher", or "" when neither value is better.
        scale: factor applied before display (100 for percentages).
    """

    key: str
    label: str
    unit: str
    better: str = "lower"
    scale: float = 1.0


METRIC_ROWS = (
    MetricRow("contour_rms_m", "contour error (to the desired path), RMS", "m"),
    MetricRow("contour_max_m", "contour error (to the desired path), max", "m"),
    MetricRow("lag_max_s", "lag behind r^d(t) along the path, max", "s"),
    MetricRow("time_pos_rms_m", "position error vs r^d(t), RMS", "m"),
    MetricRow("time_pos_max_m", "position error vs r^d(t), max", "m"),
    MetricRow("time_yaw_rms_rad", "yaw error vs r^d(t), RMS", "rad"),
    MetricRow("time_yaw_max_rad", "yaw error vs r^d(t), max", "rad"),
    MetricRow("time_rot_rms_rad", "rotation error vs r^d(t), RMS", "rad"),
    MetricRow("time_rot_max_rad", "rotation error vs r^d(t), max", "rad"),
    MetricRow("pos_rms_m", "position error vs own reference, RMS", "m"),
    MetricRow("pos_max_m", "position error vs own reference, max", "m"),
    MetricRow("yaw_rms_rad", "yaw error vs own reference, RMS", "rad"),
    MetricRow("yaw_max_rad", "yaw error vs own reference, max", "rad"),
    MetricRow("rot_rms_rad", "rotation error vs own reference, RMS", "rad"),
    MetricRow("rot_max_rad", "rotation error vs own reference, max", "rad"),
    MetricRow("cmd_wheel_peak_rad_s", "commanded wheel speed, peak", "rad/s"),
    MetricRow("cmd_joint_peak_rad_s", "commanded joint speed, peak", "rad/s"),
    MetricRow("limit_time_s", "time at a joint limit (1 % of its range)", "s"),
    MetricRow("manipulability_min", "arm manipulability, min", "", "higher"),
    MetricRow("path_completed", "desired path completed", "%", "higher", 100.0),
    MetricRow("tail_s", "tail after the operator stops", "s", ""),
    MetricRow("steps", "control steps", "", ""),
)
# reference-independent first (contour, lag), then the same reference for every entry
_COMPARED = (
    "contour_rms_m",
    "lag_max_s",
    "time_pos_rms_m",
    "time_yaw_max_rad",
    "pos_rms_m",
    "path_completed",
)
_REFERENCE_NOTE = (
    " Own reference: what each controller tracks (column header); r^d(t): the operator's "
    "commands integrated in time, the same for every entry; contour and lag are measured "
    "on the desired path itself and need no reference."
)
_BEST_NOTE_RUNS = "Bold, green: within each run, the better controller's value of the column."
_BEST_NOTE = "Bold, green: the better value of the row (lower error, lag and peaks; more path)."


def metrics_table(run: Run) -> Table:
    """One row per metric, one column per controller, the better value marked."""
    metrics = run.info.metrics
    rows = tuple(TableRow(row.label, row.unit, _cells(row, metrics)) for row in METRIC_ROWS)
    header = tuple(
        f"{title_of(m.name)}, own reference {m.reference}" if m.reference else title_of(m.name)
        for m in metrics
    )
    return Table(("metric", "unit"), header, rows, _BEST_NOTE + _REFERENCE_NOTE)


def comparison_table(runs: Sequence[Run]) -> Table:
    """One row per run and controller, one column per headline metric.

    Within each run, the better controller's value of every column is marked.
    """
    specs = [r for r in METRIC_ROWS if r.key in _COMPARED]
    header = tuple(f"{r.label} [{r.unit}]" for r in specs)
    rows: list[TableRow] = []
    for run in runs:
        metrics = run.info.metrics
        columns = [_cells(spec, metrics) for spec in specs]
        for i, m in enumerate(metrics):
            cells = tuple(column[i] for column in columns)
            rows.append(TableRow(run.label if i == 0 else "", title_of(m.name), cells))
    return Table(("run", "controller"), header, tuple(rows), _BEST_NOTE_RUNS + _REFERENCE_NOTE)


def run_facts(run: Run) -> tuple[tuple[str, str], ...]:
    """Label/value pairs describing the run: scenario, source, robot, timing, events."""
    info = run.info
    events = "; ".join(f"{e.target} blocked {e.start_s:g}-{e.end_s:g} s" for e in info.events)
    return (
        ("scenario", info.scenario),
        ("source", info.source or "simulation"),
        ("source SHA-256", info.source_sha256 or "none (simulated run)"),
        ("robot", info.robot.name),
        ("produced by coordtool", info.coordtool_version),
        ("duration", f"{info.duration_s:g} s"),
        ("operator window", f"{info.window_s[0]:g}-{info.window_s[1]:g} s"),
        ("control rate", f"{info.rate_hz:g} Hz" if math.isfinite(info.rate_hz) else "—"),
        ("seed", "none" if info.seed is None else str(info.seed)),
        ("events", events or "none"),
        ("controllers", ", ".join(run.controllers)),
    )


LIMIT_WARN_FRACTION = 0.05  # warn when a controller is at a joint limit longer than this


def limit_warnings(run: Run) -> tuple[str, ...]:
    """One line per controller that spent more than 5 % of the session at a joint limit."""
    t0, t1 = run.info.window_s
    session = t1 - t0
    out = []
    for m in run.info.metrics:
        at_limit = float(m.values.limit_time_s)
        if session > 0 and at_limit > LIMIT_WARN_FRACTION * session:
            out.append(
                f"{title_of(m.name)}: a joint was at its limit for {at_limit:.2f} s, "
                f"{at_limit / session:.0%} of the session (more than "
                f"{LIMIT_WARN_FRACTION:.0%}): choose a home further from the limits "
                "(coordtool robot check)"
            )
    return tuple(out)


def headline(run: Run) -> str:
    """One sentence per controller compared against the baseline (core.control.compared).

    The reference-independent errors (contour, lag) first, then the position error
    against r^d(t), which is the same reference for every controller.
    """
    base = run.metrics_of(BASELINE)
    sentences = []
    for name in compared(run.controllers):
        other = run.metrics_of(name)
        if base is None or other is None:
            continue
        parts = []
        for key, what, unit in (
            ("contour_rms_m", "contour error RMS", "m"),
            ("lag_max_s", "peak lag", "s"),
            ("time_pos_max_m", "peak position error vs r^d(t)", "m"),
        ):
            a, b = float(getattr(base.values, key)), float(getattr(other.values, key))
            if math.isfinite(a) and math.isfinite(b) and a > 0:
                parts.append(f"{what} {a:.3g} → {b:.3g} {unit} ({(b - a) / a:+.0%})")
        if parts:
            words = name.replace("_", " ")
            who = f"{words[:1].upper()}{words[1:]} against {BASELINE}"
            sentences.append(f"{who}: {'; '.join(parts)}.")
    return " ".join(sentences)


def _cells(row: MetricRow, metrics: Sequence[ControllerMetrics | None]) -> tuple[Cell, ...]:
    values = [_value(m, row) for m in metrics]
    shown = [_format(v, row) for v in values]
    best = _best_flags(values, shown, row.better)
    return tuple(Cell(text, flag) for text, flag in zip(shown, best, strict=True))


def _value(metrics: ControllerMetrics | None, row: MetricRow) -> float:
    if metrics is None:
        return math.nan
    return float(getattr(metrics.values, row.key)) * row.scale


def _format(value: float, row: MetricRow) -> str:
    if not math.isfinite(value):
        return "—"
    if row.key == "steps":
        return f"{value:.0f}"
    if row.unit == "%":
        return f"{value:.1f}"
    return f"{value:.4g}"


def _best_flags(values: Sequence[float], shown: Sequence[str], better: str) -> list[bool]:
    """Mark the best value(s), compared as displayed; nothing when all shown values tie."""
    pick: Callable[[Sequence[float]], float] | None = {"lower": min, "higher": max}.get(better)
    finite = [
        (float(s), i)
        for i, (v, s) in enumerate(zip(values, shown, strict=True))
        if math.isfinite(v)
    ]
    if pick is None or len(finite) < 2 or len({v for v, _ in finite}) == 1:
        return [False] * len(values)
    target = pick([v for v, _ in finite])
    winners = {i for v, i in finite if v == target}
    return [i in winners for i in range(len(values))]
