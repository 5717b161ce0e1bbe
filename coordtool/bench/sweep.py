"""Sweep benchmark: cluster start, 2 workers against 1 on long runs, per-run cost of short runs."""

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
from coordtool.sweep.batch import plan_batches
from coordtool.sweep.engine import ClusterOptions, local_cluster, run_specs
from coordtool.sweep.expand import expand
from coordtool.sweep.forkserver import ServerStart
from coordtool.sweep.resolve import check_plan
from coordtool.sweep.runner import run_one
from coordtool.sweep.spec import GridAxis, RunSpec, Setting, SourceKind, SourceRef, SweepPlan
from coordtool.sweep.store import SweepStore, read_sweep_table
from coordtool.sweep.workers import prepare_workers

__all__ = ["SCALING_TARGET", "SweepBench", "WorkerThroughput", "bench_specs", "measure_sweep"]


SCALING_TARGET = 2 * 0.9
"""Issue 16: 2 workers at least 1.8x the speed of 1, judged by ``controlled_scaling``."""


@dataclass(frozen=True, slots=True)
class WorkerThroughput:
    """One timed sweep through the engine on a local cluster of ``workers`` processes.

    Attributes:
        cluster_start_s: starting the cluster until every worker is warm (imports, robot);
            the process's first cluster also starts the workers' server.
        wall_s: the timed sweep (submit, run, store rows, compact).
        task_run_s: mean time of ``run_one`` inside the workers (from the rows' wall_s).
        busy_fraction: the workers' time spent in runs over ``workers * wall_s`` (1.0: no
            worker ever waited for the engine: scheduling, transfers, the client, the end).
        run_cpu_s: the workers' CPU time during the sweep per run (the run's own work, and
            the little the worker spends around it): what our code costs, whatever the load.
        run_stretch: ``task_run_s / run_cpu_s``: how much longer than its CPU time a run took
            (1.0 with a core of its own; more when other processes held the cores).
        load_avg_1min: the machine's load average when the sweep ended.
        server_start: how the workers' server was found or started (``ServerStart``):
            forked from this process, a new interpreter (another thread ran), or running.
    """

    workers: int
    runs: int
    wall_s: float
    runs_per_s: float
    cluster_start_s: float
    task_run_s: float
    busy_fraction: float
    run_cpu_s: float
    run_stretch: float
    load_avg_1min: float
    server_start: str


@dataclass(frozen=True, slots=True)
class SweepBench:
    """The sweep figures of ``make bench``, all measured in one run.

    Attributes:
        long_runs, long_duration_s: spaceball runs timed on 1 and 2 workers.
        long: the engine on 1 and 2 workers on those runs.
        scaling_ratio: runs/s on 2 workers over runs/s on 1, the whole ratio (2.0 is
            perfect); it is ``engine_scaling / run_cpu_ratio / stretch_ratio`` exactly:
        engine_scaling: the engine's share: work done in parallel over wall time on 2
            workers (2 x busy fraction) over that on 1: the speed-up if a run took as long
            beside another as alone (scheduling, transfers, the client, the end of the sweep).
        run_cpu_ratio: CPU time per run on 2 workers over that on 1 (1.0 if a run costs the
            same beside another; more from shared caches and memory bandwidth).
        controlled_scaling: ``engine_scaling / run_cpu_ratio``: the speed-up when each run
            gets the core it asks for: the figure judged against ``scaling_target``.
        stretch_ratio: ``run_stretch`` on 2 workers over that on 1: the environment's share
            (other processes taking the cores), not the code's.
        run_slowdown: a run's time on 2 workers over its time on 1 (``run_cpu_ratio x
            stretch_ratio``): 1.0 on two free cores, about 2 when other processes hold them.
        short_runs, short_duration_s, short_rate_hz: straight-line runs for the overhead.
        direct_run_s: mean time of ``run_one`` called in this process (no engine).
        short: the engine on 1 worker on the short runs.
        overhead_per_run_s: 1-worker wall time per short run minus the time ``run_one``
            took inside the worker: what Dask (scheduling, pickling, transfer), the client
            loop and the row store add, under the same machine load as the runs.
        overhead_vs_direct_s: 1-worker wall time per short run minus ``direct_run_s``
            (includes any difference in load between the two measurements).
        cluster_start_s: the longest start (cluster until every worker is warm).
        server_start: how the first cluster's workers' server was started (``ServerStart``).
        plan_runs, plan_s_per_run: a plan of ``plan_runs`` runs expanded, checked and
            batched on the client before anything is submitted: the time per run.
        cpu_count, load_avg_start, load_avg_1min: the machine and its load average before
            and after the figures, for reading them.
    """

    long_runs: int
    long_duration_s: float
    long: tuple[WorkerThroughput, ...]
    scaling_ratio: float
    engine_scaling: float
    run_cpu_ratio: float
    controlled_scaling: float
    scaling_target: float
    stretch_ratio: float
    run_slowdown: float
    short_runs: int
    short_duration_s: float
    short_rate_hz: float
    direct_run_s: float
    short: WorkerThroughput
    overhead_per_run_s: float
    overhead_vs_direct_s: float
    cluster_start_s: float
    server_start: str
    plan_runs: int
    plan_s_per_run: float
    cpu_count: int
    load_avg_start: float
    load_avg_1min: float

    def to_json(self) -> dict[str, object]:
        """A JSON-ready mapping (for bench.json)."""
        return asdict(self)


def bench_specs(
    runs: int, duration_s: float, rate_hz: float, first_seed: int = 0,
    scenario: str = "straight-line",
) -> tuple[RunSpec, ...]:  # fmt: skip
    """Runs of a built-in scenario differing only in their seed."""
    plan = SweepPlan(
        path="<bench>",
        sources=(SourceRef(SourceKind.SCENARIO, scenario),),
        robot=None,
        block_target=BlockTarget.BASE,
        fixed=(Setting("duration_s", duration_s), Setting("rate_hz", rate_hz)),
        grid=(GridAxis("seed", tuple(range(first_seed, first_seed + runs))),),
        draws=0,
        draw_seed=0,
        random=(),
    )
    return expand(plan)


def _workers_cpu_s(client: Client) -> float:
    """The CPU time of every worker process so far (all its threads) [s]."""
    return float(sum(client.run(time.process_time).values()))


def _timed_sweep(client: Client, specs: Sequence[RunSpec]) -> tuple[float, float, float, float]:
    """Wall time of one sweep through the engine, the mean and total run time inside the
    workers, and the workers' CPU time meanwhile."""
    with tempfile.TemporaryDirectory(prefix="coordtool-bench-") as tmp:
        store = SweepStore(Path(tmp))
        cpu0 = _workers_cpu_s(client)
        t0 = time.perf_counter()
        run_specs(specs, store, ClusterOptions(), client=client)
        wall = time.perf_counter() - t0
        cpu = _workers_cpu_s(client) - cpu0
        per_run = read_sweep_table(store.out_dir).to_pandas().groupby("run_id")["wall_s"].first()
        return wall, float(per_run.mean()), float(per_run.sum()), cpu


def _throughput(workers: int, specs: Sequence[RunSpec]) -> WorkerThroughput:
    """A new cluster (its start timed until the workers are warm), then one timed sweep."""
    start = time.perf_counter()
    server: list[ServerStart] = []  # the process's first cluster starts the server
    with local_cluster(workers, server.append) as cluster, Client(cluster) as client:
        prepare_workers(client, specs[:1])
        started = time.perf_counter() - start
        wall, task_run, busy, cpu = _timed_sweep(client, specs)
    run_cpu = cpu / len(specs)
    return WorkerThroughput(workers, len(specs), wall, len(specs) / wall, started, task_run,
                            busy / (workers * wall), run_cpu, task_run / run_cpu,
                            os.getloadavg()[0], str(server[0]))  # fmt: skip


def _plan_time(runs: int) -> float:
    """Seconds per run to expand, check and batch a plan of ``runs`` runs (2 sources)."""
    plan = SweepPlan(
        path="<bench>",
        sources=tuple(SourceRef(SourceKind.SCENARIO, s) for s in ("straight-line", "spaceball")),
        robot=None,
        block_target=BlockTarget.BASE,
        fixed=(Setting("duration_s", 5.0),),
        grid=(GridAxis("seed", tuple(range(runs // 20))),
              GridAxis("k_b", tuple(1.0 + k for k in range(10)))),
        draws=0,
        draw_seed=0,
        random=(),
    )  # fmt: skip
    t0 = time.perf_counter()
    specs = expand(plan)
    check_plan(plan, specs)
    plan_batches(specs, 2)
    return (time.perf_counter() - t0) / len(specs)


def measure_sweep(
    long_runs: int = 24, long_duration_s: float = 60.0, short_runs: int = 200,
    short_duration_s: float = 2.0, short_rate_hz: float = 50.0, plan_runs: int = 20_000,
) -> SweepBench:  # fmt: skip
    """Time the engine: 2 workers against 1 on long runs, and its cost per short run.

    Args:
        long_runs, long_duration_s: spaceball runs at 100 Hz for the scaling ratio.
        short_runs, short_duration_s, short_rate_hz: straight-line runs for the per-run
            overhead (each a few milliseconds long, so the engine's cost shows).
        plan_runs: the size of the plan whose expansion, check and batching is timed.
    """
    load_start = os.getloadavg()[0]
    long_specs = bench_specs(long_runs, long_duration_s, 100.0, scenario="spaceball")
    short_specs = bench_specs(short_runs, short_duration_s, short_rate_hz, first_seed=1000)
    run_one(short_specs[0])  # imports and the robot, in this process
    t0 = time.perf_counter()
    for spec in short_specs:
        run_one(spec)
    direct = (time.perf_counter() - t0) / len(short_specs)
    short = _throughput(1, short_specs)
    long = tuple(_throughput(n, long_specs) for n in (1, 2))
    one, two = long
    engine = 2 * two.busy_fraction / one.busy_fraction
    cpu_ratio = two.run_cpu_s / one.run_cpu_s
    return SweepBench(
        long_runs=long_runs,
        long_duration_s=long_duration_s,
        long=long,
        scaling_ratio=two.runs_per_s / one.runs_per_s,
        engine_scaling=engine,
        run_cpu_ratio=cpu_ratio,
        controlled_scaling=engine / cpu_ratio,
        scaling_target=SCALING_TARGET,
        stretch_ratio=two.run_stretch / one.run_stretch,
        run_slowdown=two.task_run_s / one.task_run_s,
        short_runs=short_runs,
        short_duration_s=short_duration_s,
        short_rate_hz=short_rate_hz,
        direct_run_s=direct,
        short=short,
        overhead_per_run_s=short.wall_s / short.runs - short.task_run_s,
        overhead_vs_direct_s=short.wall_s / short.runs - direct,
        cluster_start_s=max(t.cluster_start_s for t in (short, *long)),
        server_start=short.server_start,
        plan_runs=plan_runs,
        plan_s_per_run=_plan_time(plan_runs),
        cpu_count=os.cpu_count() or 1,
        load_avg_start=load_start,
        load_avg_1min=os.getloadavg()[0],
    )


def _main() -> None:
    parser = argparse.ArgumentParser(description="Sweep benchmark (JSON).")
    parser.add_argument("--out", type=Path, required=True, help="JSON file to write.")
    parser.add_argument("--long-runs", type=int, default=24)
    args = parser.parse_args()
    result = measure_sweep(long_runs=args.long_runs)
    args.out.write_text(json.dumps(result.to_json(), indent=2) + "\n")


if __name__ == "__main__":
    _main()
