"""What the CLI shows on a terminal: metrics and log tables, progress bars."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

from rich.console import Console
from rich.progress import BarColumn, Progress, TimeElapsedColumn
from rich.table import Table

if TYPE_CHECKING:
    from coordtool.logs.info import LogSummary
    from coordtool.results.metrics_file import FinishedRun
    from coordtool.sweep import RunProgress

__all__ = [
    "ProgressHooks",
    "console",
    "err_console",
    "print_log_summary",
    "print_metrics",
    "progress_enabled",
    "progress_hooks",
    "sweep_progress",
    "sweep_progress_text",
]

console = Console()
err_console = Console(stderr=True)


class ProgressHooks(NamedTuple):
    """A progress bar (None when piped) and the callbacks that drive it."""

    bar: Progress | None
    on_step: Callable[[int], None] | None
    on_total: Callable[[int], None] | None


def progress_enabled() -> bool:
    """Progress bars only on a terminal; quiet when piped."""
    return sys.stderr.isatty()


def progress_hooks() -> ProgressHooks:
    """A rich progress bar on a terminal (and its hooks), nothing when piped."""

    if not progress_enabled():
        return ProgressHooks(None, None, None)
    bar = Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
    )
    task = bar.add_task("simulating", total=None)
    return ProgressHooks(
        bar, lambda n: bar.update(task, advance=n), lambda total: bar.update(task, total=total)
    )


def sweep_progress_text(progress: RunProgress) -> str:
    """The counters beside a sweep's bar: ``12/24 runs, 1 failed, 3.2 runs/s, ETA 0:04``."""
    rate, eta = progress.runs_per_s, progress.eta_s
    text = f"{progress.done}/{progress.total} runs, {progress.failed} failed"
    if not math.isnan(rate):
        text += f", {rate:.3g} runs/s"
    if not math.isnan(eta):
        minutes, seconds = divmod(round(eta), 60)
        text += f", ETA {minutes}:{seconds:02d}"
    return text


def sweep_progress() -> tuple[Progress, Callable[[int], None], Callable[[RunProgress], None]]:
    """A sweep's progress bar (runs done, failed, runs per second, time left) and its hooks."""
    bar = Progress(BarColumn(), "{task.description}", TimeElapsedColumn(), console=err_console)
    task = bar.add_task("starting the workers", total=None)

    def on_total(total: int) -> None:
        bar.update(task, total=total, description=f"0/{total} runs")

    def on_run(progress: RunProgress) -> None:
        bar.update(task, completed=progress.done, description=sweep_progress_text(progress))

    return bar, on_total, on_run


def print_metrics(result: FinishedRun) -> None:
    """The metrics table of a run, one column per controller."""
    table = Table(
        title=f"{result.inputs.scenario}: metrics over the session "
        f"{result.inputs.window_s[0]:.2f}-{result.inputs.window_s[1]:.2f} s"
    )
    table.add_column("metric")
    names = list(result.metrics)
    for name in names:
        table.add_column(name, justify="right")
    rows = next(iter(result.metrics.values())).to_json().keys()
    for row in rows:
        cells = []
        for name in names:
            value = result.metrics[name].to_json()[row]
            cells.append(
                "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value)
            )
        table.add_row(row, *cells)
    console.print(table)


def print_log_summary(summary: LogSummary) -> None:
    """Topics, time range, chosen topics and what a replay lacks, as rich tables."""
    start, end = summary.start_ns / 1e9, summary.end_ns / 1e9
    console.print(
        f"[bold]{summary.path}[/bold] ({summary.format.value}): "
        f"{summary.message_count} messages, {summary.duration_s:.3f} s, "
        f"log time {start:.3f} .. {end:.3f} s",
        highlight=False,
    )
    table = Table("topic", "type", "messages", "rate [Hz]", "first [s]", "last [s]")
    table.columns[0].no_wrap = True  # topic names must stay whole to be copied into flags
    table.columns[1].overflow = "fold"
    for t in summary.topics:

        def fmt(v: float | None, spec: str) -> str:
            return "-" if v is None else format(v, spec)

        table.add_row(
            t.name,
            t.msgtype.replace("/msg/", "/"),
            str(t.count),
            fmt(t.rate_hz, ".1f"),
            fmt(t.first_s, ".3f"),
            fmt(t.last_s, ".3f"),
        )
    console.print(table)
    uses = Table("coordtool uses", "topic", "why")
    uses.columns[1].no_wrap = True
    for c in summary.choices:
        uses.add_row(c.role.value, c.topic or "-", c.reason)
    console.print(uses)
    clock = Table("topic", "time", "why", "zero stamps dropped")
    clock.columns[0].no_wrap = True
    for rule in summary.times:
        shift = (
            f", shifted {rule.offset_ns / 1e9:+.6f} s onto the log's clock"
            if rule.offset_ns
            else ""
        )
        clock.add_row(rule.topic, rule.rule.value + shift, rule.reason, str(rule.dropped))
    console.print(clock)
    for note in summary.notes:
        console.print(f"note: {note}", markup=False, highlight=False)
    if summary.replay_ready:
        console.print("replay: everything it needs is here")
    elif summary.replay_runs:
        console.print("replay: runs, but without the recorded entry (what the robot did)")
    what = "lacking for the recorded entry" if summary.replay_runs else "missing for replay"
    for item in summary.missing:
        console.print(f"{what}: {item}", markup=False, highlight=False, soft_wrap=True)
