"""The sweep benchmark's figures hang together (a tiny run of it; no timing is asserted)."""

from __future__ import annotations

import pytest

from coordtool.bench.sweep import measure_sweep


@pytest.mark.slow  # three local Dask clusters
def test_scaling_is_the_engine_over_the_machine():
    bench = measure_sweep(long_runs=4, long_duration_s=1.0, short_runs=6, plan_runs=200)
    one, two = bench.long
    assert (one.workers, two.workers) == (1, 2) and one.runs == two.runs == 4
    assert bench.scaling_ratio == pytest.approx(one.wall_s / two.wall_s)
    # runs/s = runs / wall; busy = runs x run time / (workers x wall): the ratio splits exactly
    assert bench.scaling_ratio == pytest.approx(bench.engine_scaling / bench.run_slowdown)
    # and a run's time is its CPU time stretched by the machine
    assert bench.run_slowdown == pytest.approx(bench.run_cpu_ratio * bench.stretch_ratio)
    assert bench.controlled_scaling == pytest.approx(bench.engine_scaling / bench.run_cpu_ratio)
    assert bench.scaling_ratio == pytest.approx(bench.controlled_scaling / bench.stretch_ratio)
    assert bench.scaling_target == 1.8
    for t in (*bench.long, bench.short):
        assert 0 < t.busy_fraction <= 1 and 0 < t.task_run_s * t.runs <= t.workers * t.wall_s
        assert t.cluster_start_s > 0 and t.run_cpu_s > 0 and t.load_avg_1min >= 0
        assert t.task_run_s == pytest.approx(t.run_cpu_s * t.run_stretch)
    # the first cluster starts the workers' server (unless an earlier test's did)
    assert bench.server_start == bench.short.server_start in ("forked", "executed", "running")
    assert [t.server_start for t in bench.long] == ["running", "running"]
    assert bench.overhead_per_run_s == pytest.approx(
        bench.short.wall_s / bench.short.runs - bench.short.task_run_s
    )
    assert bench.plan_runs == 200 and 0 < bench.plan_s_per_run < 1
    assert bench.cpu_count >= 1 and bench.load_avg_1min >= 0 and bench.load_avg_start >= 0
