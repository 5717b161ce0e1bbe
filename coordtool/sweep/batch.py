"""Runs grouped into Dask tasks: short runs share a task, so a task's overhead is shared."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from coordtool.core.compiled_loop import COMPILED_CONTROLLERS
from coordtool.core.control import CompensatedController
from coordtool.errors import CoordtoolError
from coordtool.sweep.resolve import base_settings
from coordtool.sweep.rows import SweepRow
from coordtool.sweep.runner import run_one
from coordtool.sweep.spec import RunSpec, SourceKind

__all__ = [
    "COMPENSATED_STEP_COST_S",
    "PLUGIN_STEP_COST_S",
    "RUN_COST_S",
    "STEP_COST_S",
    "TASK_TARGET_S",
    "Batch",
    "estimated_run_s",
    "plan_batches",
    "run_batch",
]

STEP_COST_S = 7e-6
"""A rough cost of one control step of a built-in traditional or perceptive controller,
stepped in the compiled loop [s] (CPU time: 84 ms for both on 6000 steps of spaceball,
25 ms on 2000 of straight-line): only sizes the batches."""

# The Python-stepped costs below were measured as the CPU time of run_one (metrics
# included) per step of the session: the difference of 5-s and 25-s runs at 100 Hz (best
# of 3 each), on spaceball and straight-line, in one process. Per controller and step: the
# compensated controller 83-87 us; the plug-in of docs/controllers.md (StiffTracker,
# eq. 11-12 in Python) 18.7-18.8 us; a trivial plug-in (zero velocities), that is the
# Python loop's own cost, 8.4-8.7 us; and, beside them, a compiled built-in 5.4-5.5 us.
COMPENSATED_STEP_COST_S = 85e-6
"""The same for the compensated controller, stepped in Python [s]."""

PLUGIN_STEP_COST_S = 20e-6
"""The same for a plug-in, stepped in Python [s]: the Python loop and a control law
like the documented plug-in's (its own law is unknown; the loop alone is 9 us)."""

RUN_COST_S = 1e-3
"""A rough fixed cost of a run besides its steps (inputs, plan, metrics) [s]: a 5-step run
of both controllers takes 0.9 ms of CPU, a 100-step one 2.1 ms."""

# the built-ins' costs by name; any other name is a plug-in's (PLUGIN_STEP_COST_S)
_STEP_COSTS_S = {name: STEP_COST_S for name in COMPILED_CONTROLLERS} | {
    CompensatedController.name: COMPENSATED_STEP_COST_S
}

TASK_TARGET_S = 0.25
"""About how long a task of several short runs should take [s]: Dask's few milliseconds
per task are then under 2 % of it, and the rows still arrive several times a second."""

_TASKS_PER_WORKER = 4  # at least this many tasks per worker, so that the last ones balance


@dataclass(frozen=True, slots=True)
class Batch:
    """The runs of one Dask task, run one after the other on one worker.

    Attributes:
        key: the task's Dask key: the first run's id and the number of runs, so a
            resubmitted batch is the same task.
        specs: the runs, in sweep order.
    """

    key: str
    specs: tuple[RunSpec, ...]


def estimated_run_s(spec: RunSpec) -> float:
    """A rough duration of a run (its controllers) from its steps; inf when unknown (logs).

    Only the batching uses it: a wrong estimate changes how runs are grouped, never a row.
    """
    if spec.source.kind is not SourceKind.SCENARIO:
        return math.inf
    try:
        base = base_settings(spec.source, spec.block_target)
    except CoordtoolError:
        return 0.0  # fails at once on the worker
    duration_s, rate_hz = spec.value("duration_s"), spec.value("rate_hz")
    duration_s = base.duration_s if duration_s is None else duration_s
    rate_hz = base.rate_hz if rate_hz is None else rate_hz
    if duration_s is None or rate_hz is None:
        return math.inf
    step_s = sum(_STEP_COSTS_S.get(name, PLUGIN_STEP_COST_S) for name in spec.controllers)
    return RUN_COST_S + duration_s * rate_hz * step_s


def _batch(group: Sequence[RunSpec]) -> Batch:
    """The task of these consecutive runs, keyed by the first's id and their count."""
    return Batch(f"coordtool-sweep-{group[0].run_id}-{len(group)}", tuple(group))


def _group(runs: Sequence[tuple[RunSpec, float]], target_s: float, cap: int) -> list[Batch]:
    """Consecutive runs (each with its estimated_run_s) in tasks of about ``target_s`` of
    estimated work, at most ``cap`` runs."""
    batches: list[Batch] = []
    group: list[RunSpec] = []
    cost = 0.0
    for spec, run_s in runs:
        if group and (cost + run_s > target_s or len(group) >= cap):
            batches.append(_batch(group))
            group, cost = [], 0.0
        group.append(spec)
        cost += run_s
    if group:
        batches.append(_batch(group))
    return batches


def plan_batches(specs: Sequence[RunSpec], workers: int) -> tuple[Batch, ...]:
    """Group consecutive runs into tasks of about TASK_TARGET_S each.

    A run estimated at TASK_TARGET_S or more is a task of its own; no task holds more than
    1 / _TASKS_PER_WORKER of a worker's share of the runs, so every worker gets several
    tasks. The runs of the last ``workers`` tasks are regrouped into tasks of a quarter of
    that (a run each when runs are long), so that the sweep ends evenly: a worker that is
    done waits for the others' last small task, not a whole one.

    Args:
        specs: the runs, in sweep order.
        workers: workers of the cluster (>= 1).
    """
    workers = max(1, workers)
    cap = max(1, len(specs) // (workers * _TASKS_PER_WORKER))
    runs = [(spec, estimated_run_s(spec)) for spec in specs]  # once: the tail is regrouped
    batches = _group(runs, TASK_TARGET_S, cap)
    split = max(0, len(batches) - workers)
    kept = sum(len(batch.specs) for batch in batches[:split])
    return (*batches[:split], *_group(runs[kept:], TASK_TARGET_S / _TASKS_PER_WORKER, cap))


def run_batch(specs: Sequence[RunSpec]) -> tuple[tuple[SweepRow, ...], ...]:
    """The Dask task: ``run_one`` of every run, in order (never raises for a failing run).

    Returns:
        The rows of each run, one tuple per run.
    """
    return tuple(run_one(spec) for spec in specs)
