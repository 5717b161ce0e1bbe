"""`make results`: the built-in controllers, both scenarios, seeds 0-9, into docs/results.md."""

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

from coordtool.core.control import BASELINE, COMPENSATED, PERCEPTIVE, TRADITIONAL
from coordtool.core.loop import simulate
from coordtool.core.metrics import ControllerMetrics, controller_metrics, time_reference
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot

__all__ = [
    "METRICS",
    "RATIO_METRICS",
    "build_document",
    "goal_table",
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
SEEDS = tuple(range(10))
CONTROLLERS = (TRADITIONAL, PERCEPTIVE, COMPENSATED)
COMPARED = tuple(c for c in CONTROLLERS if c != BASELINE)
METRICS = tuple(f.name for f in fields(ControllerMetrics))
RATIO_METRICS = ("pos_rms_m", "yaw_rms_rad", "contour_rms_m", "time_pos_rms_m", "lag_max_s")
GOAL_METRICS = ("contour_rms_m", "time_pos_rms_m")
GAINS = (2.0, 5.0, 10.0)
ARM_REFERENCES = ("plan", "world")
NOTES = "results-notes.md"


def run_case(
    scenario: str,
    seed: int,
    overrides: Mapping[str, Any] | None = None,
    duration_s: float | None = None,
) -> dict[str, ControllerMetrics]:
    """Metrics of every controller of CONTROLLERS on a built-in scenario at the plant's defaults.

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
    traces = simulate(robot, sc.plant, control, inputs, controllers=CONTROLLERS)
    ref = time_reference(robot, control, inputs, max(tr.steps for tr in traces))
    return {tr.controller: controller_metrics(tr, inputs.window_s, ref, robot) for tr in traces}


def _run_key(case: Case) -> tuple[Case, dict[str, ControllerMetrics]]:
    print(f"results: {case[0]} seed {case[1]} {dict(case[2]) or 'defaults'}", file=sys.stderr)
    return case, run_case(case[0], case[1], dict(case[2]))


def ratio(metrics: Metrics, name: str, controller: str = PERCEPTIVE) -> float:
    """controller / BASELINE of one metric (NaN when undefined)."""
    num = getattr(metrics[controller], name)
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


def _ratio_name(controller: str) -> str:
    return f"{controller}/{BASELINE}"


def seed_table(metrics: Metrics) -> str:
    """Every metric of every controller, and each compared one / BASELINE of RATIO_METRICS."""
    rows = []
    for name in METRICS:
        cells = [fmt(getattr(metrics[c], name)) for c in CONTROLLERS]
        ratios = [fmt(ratio(metrics, name, c)) if name in RATIO_METRICS else "" for c in COMPARED]
        rows.append([name, *cells, *ratios])
    return _table(["metric", *CONTROLLERS, *(_ratio_name(c) for c in COMPARED)], rows)


def summary_table(runs: Mapping[int, Metrics], controller: str = PERCEPTIVE) -> str:
    """Per seed controller / BASELINE of RATIO_METRICS, then their medians over the seeds."""
    rows = [
        [str(seed), *(fmt(ratio(m, n, controller)) for n in RATIO_METRICS)]
        for seed, m in runs.items()
    ]
    med = [fmt(_median(ratio(m, n, controller) for m in runs.values())) for n in RATIO_METRICS]
    rows.append(["**median**", *med])
    return _table(["seed", *(f"{n} ratio" for n in RATIO_METRICS)], rows)


def goal_table(runs: Mapping[int, Metrics]) -> str:
    """Per seed GOAL_METRICS of every controller, lag_max and tail of COMPENSATED (issue 14)."""
    header = ["seed"]
    header += [f"{c} {n}" for n in GOAL_METRICS for c in CONTROLLERS]
    header += [f"{COMPENSATED} lag_max_s", f"{COMPENSATED} tail_s", "below both"]
    rows = []
    for seed, m in runs.items():
        cells = [fmt(getattr(m[c], n)) for n in GOAL_METRICS for c in CONTROLLERS]
        below = all(
            getattr(m[COMPENSATED], n) < getattr(m[c], n)
            for n in GOAL_METRICS
            for c in CONTROLLERS
            if c != COMPENSATED
        )
        cells += [fmt(m[COMPENSATED].lag_max_s), fmt(m[COMPENSATED].tail_s)]
        rows.append([str(seed), *cells, "yes" if below else "**no**"])
    return _table(header, rows)


def median_table(runs: Mapping[int, Metrics]) -> str:
    """Median over the seeds of every metric of every controller."""
    rows = [
        [name, *(fmt(_median(getattr(m[c], name) for m in runs.values())) for c in CONTROLLERS)]
        for name in METRICS
    ]
    return _table(["metric", *(f"{c} (median)" for c in CONTROLLERS)], rows)


SENSITIVITY_METRICS = ("pos_rms_m", "contour_rms_m", "time_pos_rms_m", "lag_max_s")


def sensitivity_table(label: str, rows_in: Mapping[str, Mapping[str, Sequence[Metrics]]]) -> str:
    """One row per (setting, case, controller): medians over the seeds, and / BASELINE.

    Args:
        label: name of the varied setting (the first column).
        rows_in: setting -> case name -> runs (one per seed; medians taken over them).
    """
    rows = []
    for setting, cases in rows_in.items():
        for case, runs in cases.items():
            for c in CONTROLLERS:
                med = [fmt(_median(getattr(m[c], n) for m in runs)) for n in SENSITIVITY_METRICS]
                rat = ["" if c == BASELINE else fmt(_median(ratio(m, n, c) for m in runs))
                       for n in SENSITIVITY_METRICS[:3]]  # fmt: skip
                rows.append([setting, case, c, *med, *rat])
    header = [
        label,
        "case",
        "controller",
        *SENSITIVITY_METRICS,
        *(f"{n} ratio" for n in SENSITIVITY_METRICS[:3]),
    ]
    return _table(header, rows)


def build_document(runs: Mapping[Case, Metrics]) -> str:
    """The whole of docs/results.md from the runs of `cases()`."""

    def at(scenario: str, seed: int, **over: Any) -> Metrics:
        return runs[(scenario, seed, tuple(sorted(over.items())))]

    seeds = f"{SEEDS[0]}-{SEEDS[-1]}"
    out = [
        f"# Results: {', '.join(CONTROLLERS[:-1])} and {CONTROLLERS[-1]} controllers\n",
        "Generated by `make results` (`coordtool/bench/results.py`); do not edit by hand, "
        f"the analysis is in [{NOTES}]({NOTES}). Both built-in scenarios at their defaults "
        "(straight-line with its base blockage 6.5-8.0 s; spaceball without events), default "
        f"plant and gains, seeds {seeds}. The straight-line commands do not depend on the "
        "seed; its seeds vary only the plant's slip noise. Ratios are controller / "
        f"{BASELINE} (below 1: smaller than {BASELINE}). `{COMPENSATED}` is not in the paper "
        "(docs/theory.md C1-C8). Error statistics cover the operator's session "
        "(`window_s`), command peaks the whole run.\n",
    ]
    for scenario in SCENARIOS:
        by_seed = {seed: at(scenario, seed) for seed in SEEDS}
        out.append(f"## {scenario}\n")
        out.append(f"### {COMPENSATED} against both others, per seed\n")
        out.append(goal_table(by_seed))
        for c in COMPARED:
            out.append(f"### Ratios per seed: {c} / {BASELINE}\n")
            out.append(summary_table(by_seed, c))
        out.append("### Medians over the seeds\n")
        out.append(median_table(by_seed))
        for seed, m in by_seed.items():
            out.append(f"### {scenario}, seed {seed}\n")
            out.append(seed_table(m))
    spaceball = f"spaceball seeds {seeds} (median)"
    cases = {"straight-line seed 0": [0], spaceball: list(SEEDS)}
    sc = {"straight-line seed 0": "straight-line", spaceball: "spaceball"}

    def group(**over: Any) -> dict[str, list[Metrics]]:
        return {
            name: [at(sc[name], seed, **over) for seed in seeds] for name, seeds in cases.items()
        }

    out.append("## Sensitivity\n")
    out.append("### (a) Gains k_r = k_b = k_a (default 5)\n")
    out.append(sensitivity_table("k", {fmt(k): group(**_gain(k)) for k in GAINS}))
    out.append(
        '### (b) arm_reference (default "plan"; only the perceptive controller uses it, '
        f"{COMPENSATED} always tracks the world reference)\n"
    )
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
