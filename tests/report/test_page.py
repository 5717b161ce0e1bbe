"""The page: self-contained, every figure and table, PNG export, size of a 1-hour run."""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from coordtool.report import build_page, load_run, load_runs, write_report
from coordtool.report.figures import error_figure
from coordtool.report.tables import limit_warnings, metrics_table
from tests.support.cli import run_cli

FIGURE_TITLES = (
    "End-effector tracking errors",
    "Perceptive reference",
    "Top-down view",
    "Commanded speeds",
    "Contour error and lag",
)


@pytest.fixture(scope="module")
def html(two_run_page) -> str:
    return two_run_page[0].read_text(encoding="utf-8")


def test_page_is_self_contained(html):
    assert "<script" not in html and "<link" not in html and "@import" not in html
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)""", html)
    assert all(r.startswith("#") for r in refs), refs
    assert not re.search(r"url\(\s*['\"]?(?!#)", html), "only in-page url(#id) references"
    ids = re.findall(r'\sid="([^"]+)"', html)
    assert len(ids) == len(set(ids)), "element ids collide between inline SVGs"


def test_page_has_every_part(html, sim_dirs):
    assert html.count("<svg") == 2 * len(FIGURE_TITLES) + 1
    assert html.count('<svg role="img" aria-label="') == 2 * len(FIGURE_TITLES) + 1
    for title in (*FIGURE_TITLES, "Comparison across runs", "Errors across runs"):
        assert title in html
    for d in sim_dirs:
        info = load_run(d).info
        assert info.scenario in html and info.source in html
    assert "source SHA-256" in html and "none (simulated run)" in html
    assert re.search(r"Written by coordtool \d+\.\d+", html)
    assert "tau_base_s" in html and "wheel_speed_limit_rad_s" in html and "k_r" in html
    assert html.count('class="best"') >= 10
    assert html.count("Perceptive against traditional: contour error RMS") == 2
    assert "position error vs r^d(t), RMS" in html and "own reference r^d(s*)" in html


def test_better_value_of_each_row_is_marked(synthetic_dir):
    table = metrics_table(load_run(synthetic_dir()))
    rows = {r.label: r for r in table.rows}
    assert table.header == ("Traditional (time-based)", "Perceptive reference")
    pos = rows["position error vs own reference, RMS"].cells
    assert (pos[0].best, pos[1].best) == (False, True)  # perceptive has the smaller error
    done = rows["desired path completed"].cells
    assert (done[0].best, done[1].best) == (False, True)  # 100 % beats 97 %
    assert not any(c.best for c in rows["control steps"].cells)  # neither is better
    assert not any(c.best for c in rows["tail after the operator stops"].cells)  # tie


def test_recorded_run_is_drawn_beside_the_controllers(replay_dir, sim_dirs):
    run = load_run(replay_dir)
    assert run.controllers == ("traditional", "perceptive", "recorded")
    log = sim_dirs[0] / "log.mcap"
    assert run.info.source_sha256 == hashlib.sha256(log.read_bytes()).hexdigest()
    fig = error_figure(run)
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert titles.count("Recorded (from the log)") == 1
    page = build_page([run])
    assert page.html.count("Recorded (from the log)") >= 3  # table header, figures
    assert "log.mcap" in page.html and run.info.source_sha256 in page.html
    assert "replay&lt;&amp;&gt;" in page.html and "replay<&>" not in page.html, "escaped"


@pytest.mark.slow
def test_png_export_at_300_dpi(sim_dirs, tmp_path):
    page, png_dir = tmp_path / "report.html", tmp_path / "figures"
    summary = write_report([sim_dirs[0]], page, png_dir=png_dir)
    names = sorted(p.name for p in png_dir.iterdir())
    assert len(names) == summary.figure_count == 5
    kinds = ("errors", "progress", "topdown", "commands", "contour")
    assert names == sorted(f"straight-line-{k}.png" for k in kinds)
    with Image.open(png_dir / "straight-line-progress.png") as img:
        assert img.info["dpi"] == pytest.approx((300, 300), abs=0.1)
        assert img.size == (9 * 300, round(3.4 * 300))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures", "report.html"]


def test_report_replaces_the_old_page_whole(synthetic_dir, tmp_path):
    page = tmp_path / "report.html"
    page.write_text("old")
    write_report([synthetic_dir("a")], page)
    assert page.read_text().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "report.html"]


def test_cli_writes_the_page_without_pyplot(sim_dirs, tmp_path):
    """Through the real entry point; pyplot (global state) is never imported."""
    page = tmp_path / "out.html"
    code = (
        "import sys\n"
        "from coordtool.app.entry import main\n"
        f"sys.argv = ['coordtool', 'report', {str(sim_dirs[0])!r}, '--html', {str(page)!r}]\n"
        "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot was imported'\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    assert str(page) in done.stdout
    assert page.stat().st_size > 10_000


@pytest.mark.slow
def test_one_hour_run_page_stays_small_and_keeps_peaks(synthetic_dir, tmp_path):
    spike_at = 2345.67

    def spike(frames: dict[str, pd.DataFrame]) -> None:
        df = frames["traditional"]
        i = int(np.argmin(np.abs(df.t.to_numpy() - spike_at)))
        df.loc[i, "e_pos"] = 0.9

    run_dir = synthetic_dir("hour", duration_s=3600.0, rate_hz=100.0, edit=spike)
    (run,) = load_runs([run_dir])
    assert run.series[0].steps == 360_001
    page = build_page([run])
    size = len(page.html.encode())
    assert size < 5_000_000, f"{size / 1e6:.2f} MB"
    lines = [ln for ln in error_figure(run).axes[0].get_lines() if len(ln.get_ydata()) > 2]
    assert 2 < len(lines[0].get_ydata()) <= 3000, "decimated for drawing"
    drawn = max(float(np.nanmax(line.get_ydata())) for line in lines)
    assert drawn == 0.9


def test_measure_report_time(two_run_page):
    page, timing = two_run_page
    assert timing.runs == 2 and timing.figure_count == 11
    assert timing.html_bytes == page.stat().st_size > 100_000
    assert 0 < timing.seconds < 60


def test_time_at_a_joint_limit_is_shown_and_warned(synthetic_dir, tmp_path):
    run = load_run(synthetic_dir())  # traditional: 1 s of 4 at a limit; perceptive: none
    rows = {r.label: r for r in metrics_table(run).rows}
    cells = rows["time at a joint limit (1 % of its range)"].cells
    assert (cells[0].text, cells[1].best) == ("1", True)
    assert "arm manipulability, min" in rows
    warnings = limit_warnings(run)
    assert len(warnings) == 1
    assert warnings[0].startswith("Traditional (time-based): a joint was at its limit for 1.00 s")
    assert "25% of the session" in warnings[0]
    page = tmp_path / "page.html"
    proc = run_cli("report", str(run.directory), "--html", str(page))
    assert proc.returncode == 0, proc.stderr
    assert page.read_text().count('<p class="warning">') == 1
