"""The results tables on a tiny real run: every metric row, ratios equal to the metrics'."""

from __future__ import annotations

import math

import pytest

from coordtool.bench import results


@pytest.fixture(scope="module")
def tiny() -> dict:
    return results.run_case("straight-line", 0, duration_s=2.0)


def _rows(markdown: str) -> dict[str, list[str]]:
    rows = {}
    for line in markdown.splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def _close(cell: str, value: float) -> bool:
    return math.isclose(float(cell), value, rel_tol=1e-3, abs_tol=1e-12)


def test_seed_table_has_every_metric_and_the_metrics_ratio(tiny):
    rows = _rows(results.seed_table(tiny))
    assert set(results.METRICS) <= set(rows)
    n = len(results.CONTROLLERS)
    for name in results.RATIO_METRICS:
        cells = rows[name]
        for i, c in enumerate(results.CONTROLLERS):
            assert _close(cells[i], getattr(tiny[c], name)), (name, c)
        for j, c in enumerate(results.COMPARED):
            base = getattr(tiny[results.BASELINE], name)
            if base:
                assert _close(cells[n + j], getattr(tiny[c], name) / base), (name, c)
    assert rows["pos_max_m"][n:] == [""] * len(results.COMPARED)  # ratios only where asked


def test_summary_median_of_one_seed_is_its_ratio(tiny):
    for c in results.COMPARED:
        rows = _rows(results.summary_table({0: tiny}, c))
        expected = tiny[c].pos_rms_m / tiny[results.BASELINE].pos_rms_m
        assert _close(rows["0"][0], expected)
        assert rows["**median**"] == rows["0"]


def test_goal_table_says_whether_the_compensated_controller_is_below_both(tiny):
    rows = _rows(results.goal_table({0: tiny}))
    below = all(
        getattr(tiny[results.COMPENSATED], n) < getattr(tiny[c], n)
        for n in results.GOAL_METRICS
        for c in results.CONTROLLERS
        if c != results.COMPENSATED
    )
    assert rows["0"][-1] == ("yes" if below else "**no**")
    assert _close(rows["0"][0], tiny[results.TRADITIONAL].contour_rms_m)


def test_document_has_every_section(tiny):
    doc = results.build_document({case: tiny for case in results.cases()})
    for heading in (
        "## straight-line",
        "## spaceball",
        "### spaceball, seed 9",
        "### compensated against both others, per seed",
        "### (a) Gains",
        "### (b) arm_reference",
        results.NOTES,
    ):
        assert heading in doc
