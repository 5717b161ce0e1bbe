"""Build the report page from result directories and write it (and optional PNGs)."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined
from markupsafe import Markup
from matplotlib.figure import Figure

from coordtool import __version__
from coordtool.report.compare import comparison_error_figure
from coordtool.report.context import (
    ComparisonSection,
    FigureBlock,
    PageContext,
    RunSection,
)
from coordtool.report.figures import (
    commands_figure,
    contour_lag_figure,
    error_figure,
    progress_figure,
    topdown_figure,
)
from coordtool.report.output import write_atomic
from coordtool.report.render import render_png, render_svg
from coordtool.report.tables import (
    comparison_table,
    headline,
    limit_warnings,
    metrics_table,
    run_facts,
)
from coordtool.results.load import load_runs
from coordtool.results.model import Run

__all__ = ["RenderedPage", "ReportSummary", "build_page", "report_version", "write_report"]

TEMPLATE = "report.html.j2"
_TEMPLATES = Path(__file__).parent / "templates"


@dataclass(frozen=True, slots=True)
class _FigureKind:
    key: str
    title: str
    caption: str
    build: Callable[[Run], Figure | None]


_RUN_FIGURES = (
    _FigureKind(
        "errors",
        "End-effector tracking errors",
        "Position and yaw error of each controller against its own reference, one block "
        "per controller, on the same scales (the shape of the paper's Figs. 4-5). "
        "Shaded: blocking intervals; dotted: the operator's last command.",
        error_figure,
    ),
    _FigureKind(
        "progress",
        "Perceptive reference",
        "For each controller that plans by progress: s_b and s_a project the measured base "
        "and arm onto their plans (eq. 15); s* = min(s_b, s_a) drives both (eq. 16). The "
        "operator's own progress s_d for scale.",
        progress_figure,
    ),
    _FigureKind(
        "topdown",
        "Top-down view",
        "Desired end-effector path (grey), actual end-effector (solid) and base (dashed) "
        "paths of each controller.",
        topdown_figure,
    ),
    _FigureKind(
        "commands",
        "Commanded speeds",
        "Wheel and joint speeds as commanded (before saturation) with their limits (dashed).",
        commands_figure,
    ),
    _FigureKind(
        "contour",
        "Contour error and lag",
        "Contour error: distance from the end-effector to the desired path, fair to every "
        "controller. Lag: how far behind the operator's timing the end-effector is.",
        contour_lag_figure,
    ),
)


@dataclass(frozen=True, slots=True)
class RenderedPage:
    """A finished page in memory: the HTML and, if asked for, every figure as PNG."""

    html: str
    pngs: tuple[tuple[str, bytes], ...]
    figure_count: int


@dataclass(frozen=True, slots=True)
class ReportSummary:
    """What ``write_report`` wrote."""

    html_path: Path
    html_bytes: int
    figure_count: int
    png_paths: tuple[Path, ...]


def report_version() -> str:
    """The version of coordtool writing the report."""
    return __version__


def write_report(
    directories: Sequence[Path], html_path: Path, png_dir: Path | None = None
) -> ReportSummary:
    """Load result directories and write one self-contained HTML report.

    Everything is loaded, drawn and rendered in memory first; then the PNGs (if any)
    and last the HTML are written atomically, so a failure leaves no half-written page.

    Args:
        directories: result directories of ``coordtool simulate`` / ``coordtool replay``.
        html_path: the HTML file to write (checked by the app: app.outputs.check_out).
        png_dir: if given, also write every figure there as a 300 dpi PNG (created if
            missing).

    Returns:
        What was written.

    Raises:
        BadResultError: bad or inconsistent input, or an output path that cannot be used.
    """
    runs = load_runs([Path(d) for d in directories])
    page = build_page(runs, with_png=png_dir is not None)
    return write_page(page, Path(html_path), None if png_dir is None else Path(png_dir))


def write_page(page: RenderedPage, html_path: Path, png_dir: Path | None) -> ReportSummary:
    """Write a rendered page: its PNGs first (if png_dir is given), the HTML last, each atomically.

    Missing folders are made; the paths are checked up front by the app (check_out).

    Raises:
        BadResultError: a file cannot be written.
    """
    png_paths: list[Path] = []
    if png_dir is not None:
        for name, data in page.pngs:
            write_atomic(png_dir / name, data)
            png_paths.append(png_dir / name)
    data = page.html.encode("utf-8")
    write_atomic(html_path, data)
    return ReportSummary(html_path, len(data), page.figure_count, tuple(png_paths))


def build_page(runs: Sequence[Run], *, with_png: bool = False) -> RenderedPage:
    """Draw every figure and render the page from the template.

    Args:
        runs: loaded runs (at least one).
        with_png: also render each figure as 300 dpi PNG.

    Returns:
        The HTML text and the PNGs as (file name, bytes).
    """
    pngs: list[tuple[str, bytes]] = []
    sections = []
    stems = _png_stems([run.label for run in runs])
    for i, run in enumerate(runs):
        anchor = f"run-{i + 1}"
        blocks = []
        for kind in _RUN_FIGURES:
            fig = kind.build(run)
            if fig is None:
                continue
            blocks.append(_block(fig, f"{anchor}-{kind.key}", kind.title, kind.caption))
            if with_png:
                pngs.append((f"{stems[i]}-{kind.key}.png", render_png(fig)))
        sections.append(_section(run, anchor, tuple(blocks)))
    comparison = None
    if len(runs) > 1:
        fig = comparison_error_figure(runs)
        caption = (
            "Position and yaw errors of every run overlaid, one row per controller, "
            "shared scales per column; each run's blocking intervals lightly shaded."
        )
        block = _block(fig, "comparison-errors", "Errors across runs", caption)
        if with_png:
            pngs.append(("comparison-errors.png", render_png(fig)))
        comparison = ComparisonSection(comparison_table(runs), (block,))
    title = (
        f"coordtool report: {runs[0].label}"
        if len(runs) == 1
        else f"coordtool report: {len(runs)} runs"
    )
    context = PageContext(title, report_version(), tuple(sections), comparison)
    count = sum(len(s.figures) for s in sections) + (1 if comparison else 0)
    return RenderedPage(_render(context), tuple(pngs), count)


def _block(fig: Figure, key: str, title: str, caption: str) -> FigureBlock:
    return FigureBlock(key, title, caption, Markup(render_svg(fig, salt=key, label=title)))


def _section(run: Run, anchor: str, figures: tuple[FigureBlock, ...]) -> RunSection:
    info = run.info
    return RunSection(
        anchor=anchor,
        label=run.label,
        directory=str(run.directory),
        scenario=info.scenario,
        source=info.source or "simulation",
        source_sha256=info.source_sha256 or "",
        coordtool_version=info.coordtool_version,
        facts=run_facts(run),
        headline=headline(run),
        warnings=limit_warnings(run),
        metrics=metrics_table(run),
        figures=figures,
        settings=info.settings,
    )


def _render(context: PageContext) -> str:
    env = Environment(
        loader=FileSystemLoader(_TEMPLATES),
        autoescape=True,
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    return env.get_template(TEMPLATE).render(page=context)


def _png_stems(labels: Sequence[str]) -> list[str]:
    """File-name-safe, distinct stems for the runs' PNG files."""
    stems: list[str] = []
    for i, label in enumerate(labels):
        stem = re.sub(r"[^A-Za-z0-9._-]+", "-", label).strip("-.") or "run"
        stems.append(stem if stem not in stems and stem != "comparison" else f"{stem}-{i + 1}")
    return stems
