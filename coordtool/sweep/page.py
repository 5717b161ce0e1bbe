"""The HTML page of a sweep directory: tables and metric-versus-parameter figures."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from jinja2 import Environment, StrictUndefined
from markupsafe import Markup

from coordtool import __version__
from coordtool.core.control import BASELINE, compared
from coordtool.report.page import RenderedPage, ReportSummary, write_page
from coordtool.report.render import render_png, render_svg
from coordtool.sweep.figures import sweep_figures
from coordtool.sweep.summary import SweepSummary, controller_stats, load_sweep

__all__ = [
    "TABLE_METRICS",
    "build_sweep_page",
    "paired_wins",
    "write_sweep_report",
]

TABLE_METRICS = ("pos_rms_m", "pos_max_m", "contour_rms_m", "yaw_rms_rad", "lag_max_s",
                 "path_completed")  # fmt: skip
MAX_FAILED_SHOWN = 50

_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{{ title }}</title>
<style>
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border-bottom: 1px solid #ddd; padding: 0.25em 0.7em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
figure { margin: 1.5em 0; } figcaption { font-size: 0.85em; color: #555; }
code { font-size: 0.9em; }
</style></head><body>
<h1>{{ title }}</h1>
<p>{{ summary.runs }} runs ({{ summary.ok_runs }} finished, {{ summary.failed|length }} failed)
from <code>{{ summary.directory }}</code>; sources: {{ summary.sources|join(", ") }}.
Written by coordtool {{ version }}.</p>
{% if wins %}<p>{{ wins }}</p>{% endif %}
<h2>Parameters varied</h2>
<table><tr><th>parameter</th><th>levels</th><th>min</th><th>max</th></tr>
{% for p in params %}<tr><td>{{ p[0] }}</td><td>{{ p[1] }}</td><td>{{ p[2] }}</td>
<td>{{ p[3] }}</td></tr>{% endfor %}</table>
<h2>Metrics over all finished runs</h2>
<table><tr><th>metric</th><th>controller</th><th>mean</th><th>median</th><th>max</th>
<th>runs</th></tr>
{% for s in stats %}<tr><td>{{ s.metric }}</td><td>{{ s.controller }}</td>
<td>{{ "%.4g"|format(s.mean) }}</td><td>{{ "%.4g"|format(s.median) }}</td>
<td>{{ "%.4g"|format(s.max) }}</td><td>{{ s.runs }}</td></tr>{% endfor %}</table>
{% for f in figures %}<figure id="{{ f.key }}"><h3>{{ f.title }}</h3>{{ f.svg }}
<figcaption>{{ f.caption }}</figcaption></figure>{% endfor %}
{% if summary.failed %}<h2>Failed runs</h2>
<table><tr><th>run</th><th>source</th><th>error</th></tr>
{% for r in summary.failed[:max_failed] %}<tr><td><code>{{ r.run_id }}</code></td>
<td>{{ r.source }}</td><td style="text-align:left">{{ r.error }}</td></tr>{% endfor %}
</table>{% endif %}
</body></html>
"""


@dataclass(frozen=True, slots=True)
class _Block:
    key: str
    title: str
    caption: str
    svg: Markup


def paired_wins(summary: SweepSummary, metric: str = "pos_rms_m") -> str:
    """A sentence per compared controller: in how many runs it beat the baseline."""
    names = compared(summary.controllers)
    if not names:
        return ""
    wide = summary.rows.pivot_table(index="run_id", columns="controller", values=metric)
    sentences = []
    for name in (n for n in names if n in wide and BASELINE in wide):  # a metric all NaN: none
        pair = wide[[name, BASELINE]].dropna()
        wins = int((pair[name] < pair[BASELINE]).sum())
        sentences.append(f"The {name} controller has the lower {metric} in {wins} of "
                         f"{len(pair)} finished runs (against {BASELINE}).")  # fmt: skip
    return " ".join(sentences)


def _param_rows(summary: SweepSummary) -> list[tuple[str, str, str, str]]:
    out = []
    for name in summary.varied:
        values = summary.rows[name].dropna()
        out.append((name, str(values.nunique()), f"{values.min():g}", f"{values.max():g}"))
    return out


def build_sweep_page(
    summary: SweepSummary, version: str, *, with_png: bool = False
) -> RenderedPage:
    """Draw the sweep's figures and render its page.

    Args:
        summary: the loaded sweep.
        version: coordtool version shown on the page.
        with_png: also render each figure as 300 dpi PNG.
    """
    blocks, pngs = [], []
    for fig in sweep_figures(summary):
        key = f"sweep-{fig.key}"
        blocks.append(_Block(key, fig.title, fig.caption,
                             Markup(render_svg(fig.figure, salt=key))))  # fmt: skip
        if with_png:
            pngs.append((f"{key}.png", render_png(fig.figure)))
    stats = [s for metric in TABLE_METRICS for s in controller_stats(summary, metric)]
    env = Environment(autoescape=True, undefined=StrictUndefined)
    html = env.from_string(_TEMPLATE).render(
        title=f"coordtool sweep: {summary.directory.name}",
        summary=summary,
        version=version,
        wins=paired_wins(summary),
        params=_param_rows(summary),
        stats=stats,
        figures=blocks,
        max_failed=MAX_FAILED_SHOWN,
    )
    return RenderedPage(html, tuple(pngs), len(blocks))


def write_sweep_report(
    directory: Path, html_path: Path, png_dir: Path | None = None
) -> ReportSummary:
    """Load a sweep directory and write its self-contained HTML page (and PNGs).

    Everything is drawn in memory first, then written atomically (PNGs, then the page).

    Args:
        directory: a ``coordtool sweep`` output directory.
        html_path: the HTML file to write (checked by the app: app.outputs.check_out).
        png_dir: if given, also write every figure there as a 300 dpi PNG.

    Raises:
        BadResultError: no sweep rows in the directory, or an unusable output path.
    """
    page = build_sweep_page(load_sweep(Path(directory)), __version__, with_png=png_dir is not None)
    return write_page(page, Path(html_path), None if png_dir is None else Path(png_dir))
