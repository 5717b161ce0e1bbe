"""`make results`: both controllers on the built-in scenarios, seeds 0-4, into docs/results.md."""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

from coordtool.core.control import BASELINE, DEFAULT_CONTROLLERS, PERCEPTIVE
from coordtool.core.metrics import ControllerMetrics
from coordtool.results.directory import run
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot

__all__ = [
    "METRICS",
    "RATIO_METRICS",
    "build_document",
    "main",
    "ratio",
    "run_case",
    "seed_table",
    "sensitivity_table",
    "summary_table",
]

Metrics = Mapping[str, ControllerMetrics]
Case = tuple[str, int, tuple[tuple[str, Any], ...]]  # scenario, seed, controller overrides

SCENARIOS = ("straight-line", "spaceball")
SEEDS = (0, 1, 2, 3, 4)
CONTROLLERS = DEFAULT_CONTROLLERS
METRICS = tuple(f.name for f in fields(ControllerMetrics))
RATIO_METRICS = ("pos_rms_m", "yaw_rms_rad", "contour_rms_m", "lag_max_s")
GAINS = (2.0, 5.0, 10.0)
ARM_REFERENCES = ("plan", "world")
NOTES = "results-notes.md"


def run_case(
    scenario: str,
    seed: int,
    overrides: Mapping[str, Any] | None = None,
    duration_s: float | None = None,
) -> dict[str, ControllerMetrics]:
    """Metrics of both controllers on a built-in scenario at the plant's defaults.

    Args:
        scenario: built-in scenario name (with its default events).
        seed: seed of the operator (spaceball) and of the plant's slip noise.
        overrides: ControllerSettings fields to change from the scenario's.
        duration_s: session length, None for the scenario's.
    """
    robot = load_robot()
    sc = load_scenario(scenario)
    inputs = build_inputs(sc, robot, duration_s=duration_s, seed=seed)
    control = replace(sc.controller, **dict(overrides or {}))
    return dict(run(robot, sc.plant, control, inputs).metrics)


def _run_key(case: Case) -> tuple[Case, dict[str, ControllerMetrics]]:
    print(f"results: {case[0]} seed {case[1]} {dict(case[2]) or 'defaults'}", file=sys.stderr)
    return case, run_case(case[0], case[1], dict(case[2]))


def ratio(metrics: Metrics, name: str) -> float:
    """perceptive / traditional of one metric (NaN when undefined)."""
    num = getattr(metrics[PERCEPTIVE], name)
    den = getattr(metrics[BASELINE], name)
    if num is None or den is None or den == 0:
        return math.nan
    return float(num) / float(den)


def fmt(value: float | int | None) -> str:
    """A table cell: integers as is, floats to 4 significant digits, None as a dash."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def _median(values: Iterable[float | int | None]) -> float | None:
    kept = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    return statistics.median(kept) if kept else None


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def seed_table(metrics: Metrics) -> str:
    """Every metric of both controllers, and perceptive/traditional of RATIO_METRICS."""
    rows = []
    for name in METRICS:
        r = fmt(ratio(metrics, name)) if name in RATIO_METRICS else ""
        rows.append([name, *(fmt(getattr(metrics[c], name)) for c in CONTROLLERS), r])
    return _table(["metric", *CONTROLLERS, "perceptive/traditional"], rows)


def summary_table(runs: Mapping[int, Metrics]) -> str:
    """Per seed the ratios of RATIO_METRICS, then their medians over the seeds."""
    rows = [[str(seed), *(fmt(ratio(m, n)) for n in RATIO_METRICS)] for seed, m in runs.items()]
    med = [fmt(_median(ratio(m, n) for m in runs.values())) for n in RATIO_METRICS]
    rows.append(["**median**", *med])
    return _table(["seed", *(f"{n} ratio" for n in RATIO_METRICS)], rows)


def median_table(runs: Mapping[int, Metrics]) -> str:
    """Median over the seeds of every metric of both controllers."""
    rows = [
        [name, *(fmt(_median(getattr(m[c], name) for m in runs.values())) for c in CONTROLLERS)]
        for name in METRICS
    ]
    return _table(["metric", *(f"{c} (median)" for c in CONTROLLERS)], rows)


def sensitivity_table(label: str, rows_in: Mapping[str, Mapping[str, Sequence[Metrics]]]) -> str:
    """One row per (case, setting): medians of pos_rms of both controllers and the ratios.

    Args:
        label: name of the varied setting (the first column).
        rows_in: setting -> case name -> runs (one per seed; medians taken over them).
    """
    rows = []
    for setting, cases in rows_in.items():
        for case, runs in cases.items():
            pos = [fmt(_median(m[c].pos_rms_m for m in runs)) for c in CONTROLLERS]
            rat = [fmt(_median(ratio(m, n) for m in runs)) for n in RATIO_METRICS]
            rows.append([setting, case, *pos, *rat])
    header = [
        label,
        "case",
        *(f"{c} pos_rms_m" for c in CONTROLLERS),
        *(f"{n} ratio" for n in RATIO_METRICS),
    ]
    return _table(header, rows)


def build_document(runs: Mapping[Case, Metrics]) -> str:
    """The whole of docs/results.md from the runs of `cases()`."""

    def at(scenario: str, seed: int, **over: Any) -> Metrics:
        return runs[(scenario, seed, tuple(sorted(over.items())))]

    out = [
        "# Results: traditional vs perceptive controller\n",
        "Generated by `make results` (`coordtool/bench/results.py`); do not edit by hand, "
        f"the analysis is in [{NOTES}]({NOTES}). Both built-in scenarios at their defaults "
        "(straight-line with its base blockage 6.5-8.0 s; spaceball without events), default "
        "plant and gains, seeds 0-4. The straight-line commands do not depend on the seed; "
        "its seeds vary only the plant's slip noise. Ratios are perceptive / traditional "
        "(below 1: perceptive smaller). Error statistics cover the operator's session "
        "(`window_s`), command peaks the whole run.\n",
    ]
    for scenario in SCENARIOS:
        by_seed = {seed: at(scenario, seed) for seed in SEEDS}
        out.append(f"## {scenario}\n")
        out.append("### Ratios per seed\n")
        out.append(summary_table(by_seed))
        out.append("### Medians over the seeds\n")
        out.append(median_table(by_seed))
        for seed, m in by_seed.items():
            out.append(f"### {scenario}, seed {seed}\n")
            out.append(seed_table(m))
    cases = {"straight-line seed 0": [0], "spaceball seeds 0-4 (median)": list(SEEDS)}
    sc = {"straight-line seed 0": "straight-line", "spaceball seeds 0-4 (median)": "spaceball"}

    def group(**over: Any) -> dict[str, list[Metrics]]:
        return {
            name: [at(sc[name], seed, **over) for seed in seeds] for name, seeds in cases.items()
        }

    out.append("## Sensitivity\n")
    out.append("### (a) Gains k_r = k_b = k_a (default 5)\n")
    out.append(sensitivity_table("k", {fmt(k): group(**_gain(k)) for k in GAINS}))
    out.append('### (b) arm_reference (default "plan"; only the perceptive controller uses it)\n')
    out.append(sensitivity_table("arm_reference", {a: group(**_arm(a)) for a in ARM_REFERENCES}))
    return "\n".join(out)


def _gain(k: float) -> dict[str, Any]:
    return {} if k == 5.0 else {"k_a": k, "k_b": k, "k_r": k}


def _arm(reference: str) -> dict[str, Any]:
    return {} if reference == "plan" else {"arm_reference": reference}


def cases() -> list[Case]:
    """Every distinct run the document needs (defaults shared by the tables)."""
    overs = [{}, *(_gain(k) for k in GAINS), *(_arm(a) for a in ARM_REFERENCES)]
    out: list[Case] = []
    for over in overs:
        key = tuple(sorted(over.items()))
        for scenario in SCENARIOS:
            seeds = SEEDS if (not key or scenario == "spaceball") else (0,)
            out += [(scenario, seed, key) for seed in seeds if (scenario, seed, key) not in out]
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Run every case (in parallel processes) and write the markdown file."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, required=True, help="markdown file to write")
    parser.add_argument("--jobs", type=int, default=2, help="parallel processes")
    args = parser.parse_args(argv)
    todo = cases()
    print(f"results: {len(todo)} runs", file=sys.stderr)
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            runs = dict(pool.map(_run_key, todo))
    else:
        runs = dict(map(_run_key, todo))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(build_document(runs))
    print(f"results: wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
