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


def test_seed_table_has_every_metric_and_the_metrics_ratio(tiny):
    rows = _rows(results.seed_table(tiny))
    assert set(results.METRICS) <= set(rows)
    for name in results.RATIO_METRICS:
        trad, perc, ratio = (float(c) for c in rows[name])
        expected = getattr(tiny["perceptive"], name) / getattr(tiny["traditional"], name)
        assert math.isclose(ratio, expected, rel_tol=1e-3), name
        assert math.isclose(trad, getattr(tiny["traditional"], name), rel_tol=1e-3)
        assert math.isclose(perc, getattr(tiny["perceptive"], name), rel_tol=1e-3)
    assert rows["pos_max_m"][2] == ""  # ratios only where asked for


def test_summary_median_of_one_seed_is_its_ratio(tiny):
    rows = _rows(results.summary_table({0: tiny}))
    expected = results.ratio(tiny, "pos_rms_m")
    assert math.isclose(float(rows["0"][0]), expected, rel_tol=1e-3)
    assert rows["**median**"] == rows["0"]


def test_document_has_every_section(tiny):
    doc = results.build_document({case: tiny for case in results.cases()})
    for heading in (
        "## straight-line",
        "## spaceball",
        "### spaceball, seed 4",
        "### (a) Gains",
        "### (b) arm_reference",
        results.NOTES,
    ):
        assert heading in doc
