"""Sweep benchmark: runs per second on 1 and 2 local workers, and the engine's per-run overhead."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from dask.distributed import Client

from coordtool.core.commands import BlockTarget
from coordtool.sweep.engine import ClusterOptions, local_cluster, run_specs
from coordtool.sweep.expand import expand
from coordtool.sweep.runner import run_one
from coordtool.sweep.spec import GridAxis, RunSpec, Setting, SourceKind, SourceRef, SweepPlan
from coordtool.sweep.store import SweepStore, read_sweep_table

__all__ = ["SweepBench", "WorkerThroughput", "bench_specs", "measure_sweep"]


@dataclass(frozen=True, slots=True)
class WorkerThroughput:
    """Runs per second of the Dask engine on a local cluster of ``workers`` processes.

    Attributes:
        cluster_start_s: starting the cluster and warming every worker (imports, robot),
            not counted in the rate.
        wall_s: the timed sweep (submit, run, store rows, compact).
        task_run_s: mean time of ``run_one`` inside the workers (from the rows' wall_s).
    """

    workers: int
    runs: int
    wall_s: float
    runs_per_s: float
    cluster_start_s: float
    task_run_s: float


@dataclass(frozen=True, slots=True)
class SweepBench:
    """The sweep figures of ``make bench``.

    Attributes:
        runs: runs timed per configuration; duration_s, rate_hz: each run's length and rate.
        direct_run_s: mean time of ``run_one`` called in this process (no engine).
        direct_runs_per_s: its inverse.
        throughput: the engine on 1 and 2 workers.
        scaling_ratio: runs/s on 2 workers over runs/s on 1 (2.0 is perfect).
        overhead_per_run_s: 1-worker wall time per run minus the time ``run_one`` took
            inside the worker: what Dask (scheduling, pickling, transfer) and the row store
            add to each run, measured under the same machine load as the run itself.
        overhead_vs_direct_s: 1-worker wall time per run minus ``direct_run_s`` (includes
            any difference in load between the two measurements).
        cpu_count, load_avg_1min: the machine, for reading the figures.
    """

    runs: int
    duration_s: float
    rate_hz: float
    direct_run_s: float
    direct_runs_per_s: float
    throughput: tuple[WorkerThroughput, ...]
    scaling_ratio: float
    overhead_per_run_s: float
    overhead_vs_direct_s: float
    cpu_count: int
    load_avg_1min: float

    def to_json(self) -> dict[str, object]:
        """A JSON-ready mapping (for bench.json)."""
        return asdict(self)


def bench_specs(
    runs: int, duration_s: float, rate_hz: float, first_seed: int = 0
) -> tuple[RunSpec, ...]:
    """Straight-line runs differing only in their seed."""
    plan = SweepPlan(
        path="<bench>",
        sources=(SourceRef(SourceKind.SCENARIO, "straight-line"),),
        robot=None,
        block_target=BlockTarget.BASE,
        fixed=(Setting("duration_s", duration_s), Setting("rate_hz", rate_hz)),
        grid=(GridAxis("seed", tuple(range(first_seed, first_seed + runs))),),
        draws=0,
        draw_seed=0,
        random=(),
    )
    return expand(plan)


def _timed_sweep(client: Client, specs: Sequence[RunSpec]) -> tuple[float, float]:
    """Wall time of one sweep through the engine, and the mean run time inside the workers."""
    with tempfile.TemporaryDirectory(prefix="coordtool-bench-") as tmp:
        store = SweepStore(Path(tmp))
        t0 = time.perf_counter()
        run_specs(specs, store, ClusterOptions(), client=client)
        wall = time.perf_counter() - t0
        per_run = read_sweep_table(store.out_dir).to_pandas().groupby("run_id")["wall_s"]
        return wall, float(per_run.first().mean())


def _throughput(
    workers: int, batches: Sequence[Sequence[RunSpec]], warm: RunSpec
) -> WorkerThroughput:
    """The best of several batches (new run ids each, so no result is reused)."""
    start = time.perf_counter()
    with local_cluster(workers) as cluster, Client(cluster) as client:
        client.run(run_one, warm)  # imports and the robot, on every worker
        started = time.perf_counter() - start
        wall, task_run = min(_timed_sweep(client, batch) for batch in batches)
    runs = len(batches[0])
    return WorkerThroughput(workers, runs, wall, runs / wall, started, task_run)


def measure_sweep(runs: int = 16, duration_s: float = 2.0, rate_hz: float = 50.0,
                  workers: Sequence[int] = (1, 2), repeats: int = 2) -> SweepBench:  # fmt: skip
    """Time the same kind of runs called directly and through the engine on 1 and 2 workers.

    Every figure is the best of ``repeats`` batches, which damps other load on the machine.

    Args:
        runs: runs per batch (straight-line, different seeds).
        duration_s: session length of each run.
        rate_hz: control rate of each run.
        workers: local cluster sizes; the first two give the scaling ratio.
        repeats: batches per configuration.
    """
    batches = [bench_specs(runs, duration_s, rate_hz, first_seed=r * runs) for r in range(repeats)]
    warm = bench_specs(1, duration_s, rate_hz, first_seed=10_000)[0]
    run_one(warm)
    direct = min(_direct_run_s(batch) for batch in batches)
    results = tuple(_throughput(n, batches, warm) for n in workers)
    one = results[0]
    scaling = results[1].runs_per_s / one.runs_per_s if len(results) > 1 else float("nan")
    return SweepBench(
        runs=runs,
        duration_s=duration_s,
        rate_hz=rate_hz,
        direct_run_s=direct,
        direct_runs_per_s=1.0 / direct,
        throughput=results,
        scaling_ratio=scaling,
        overhead_per_run_s=one.wall_s / one.runs - one.task_run_s,
        overhead_vs_direct_s=one.wall_s / one.runs - direct,
        cpu_count=os.cpu_count() or 1,
        load_avg_1min=os.getloadavg()[0],
    )


def _direct_run_s(specs: Sequence[RunSpec]) -> float:
    t0 = time.perf_counter()
    for spec in specs:
        run_one(spec)
    return (time.perf_counter() - t0) / len(specs)


def _main() -> None:
    parser = argparse.ArgumentParser(description="Sweep benchmark (JSON).")
    parser.add_argument("--out", type=Path, required=True, help="JSON file to write.")
    parser.add_argument("--runs", type=int, default=16)
    args = parser.parse_args()
    result = measure_sweep(runs=args.runs)
    args.out.write_text(json.dumps(result.to_json(), indent=2) + "\n")


if __name__ == "__main__":
    _main()
