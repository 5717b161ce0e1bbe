"""Sweeps at scale: batching of short runs, plan-size limit, progress figures, shipped plans,
the workers' file check."""

from __future__ import annotations

import math
import os
import pty
import re
import subprocess
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest
from dask.distributed import Client, LocalCluster

from coordtool.app.console import sweep_progress_text
from coordtool.bench.sweep import bench_specs
from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.sweep import (
    ClusterOptions,
    RunProgress,
    SweepRow,
    SweepStore,
    expand,
    load_plan,
    parse_plan,
    rows_to_table,
    run_one,
    run_specs,
)
from coordtool.sweep.batch import (
    COMPENSATED_STEP_COST_S,
    PLUGIN_STEP_COST_S,
    RUN_COST_S,
    STEP_COST_S,
    TASK_TARGET_S,
    estimated_run_s,
    plan_batches,
    run_batch,
)
from coordtool.sweep.expand import MAX_RUNS, plan_size
from coordtool.sweep.plans import BUILTIN_PLANS, plan_file
from coordtool.sweep.resolve import check_plan, settings_of
from coordtool.sweep.spec import Setting
from coordtool.sweep.store import has_sweep_rows
from coordtool.sweep.workers import worker_files
from tests.support.cli import COORDTOOL, assert_one_line_error, run_cli
from tests.sweep.sweep_helpers import frame_without_timing, sweep_frame

DOCS = Path(__file__).resolve().parents[2] / "docs"
PLUG_IN = "tests.support.plugin_controller:StiffTracker"


def test_short_runs_share_tasks_long_runs_do_not():
    short = bench_specs(64, 2.0, 50.0)  # 100 steps: a few milliseconds each
    long = bench_specs(6, 600.0, 100.0, first_seed=100)  # 60,000 steps: a task each
    assert estimated_run_s(short[0]) < TASK_TARGET_S <= estimated_run_s(long[0])
    batches = plan_batches((*short, *long), workers=2)
    flat = [spec for batch in batches for spec in batch.specs]
    assert flat == [*short, *long]  # every run once, in sweep order
    assert len({b.key for b in batches}) == len(batches)
    assert all(len(b.specs) == 1 for b in batches if b.specs[0] in long)
    grouped = [b for b in batches if b.specs[0] in short]
    assert len(grouped) < len(short) and max(len(b.specs) for b in grouped) > 1
    for b in grouped:
        assert sum(estimated_run_s(s) for s in b.specs[:-1]) <= TASK_TARGET_S
    # every worker gets several tasks, so that the sweep ends evenly
    assert len(plan_batches(short, workers=4)) >= 16
    assert [len(b.specs) for b in plan_batches(short[:3], workers=8)] == [1, 1, 1]


def test_the_last_tasks_are_small_so_that_the_sweep_ends_evenly():
    runs = bench_specs(24, 60.0, 100.0, scenario="spaceball")  # about 2 runs a task
    for workers in (1, 2, 4):
        batches = plan_batches(runs, workers)
        assert [s for b in batches for s in b.specs] == list(runs)  # each once, in order
        assert len({b.key for b in batches}) == len(batches)
        sizes = [len(b.specs) for b in batches]
        assert max(sizes) <= 2 and sizes[-workers:] == [1] * workers  # the last: one run each
    short = bench_specs(200, 2.0, 50.0)  # short runs: the tail in a few tasks, not 50
    assert [len(b.specs) for b in plan_batches(short, 1)] == [50, 50, 50, 26, 24]


def test_runs_of_python_stepped_controllers_share_tasks_by_their_cost():
    """Runs of 3,000 steps: the compiled built-ins' share tasks, a plug-in's fewer to a task,
    the compensated controller's (about a task's worth each) one to a task."""
    runs = bench_specs(40, 30.0, 100.0, scenario="spaceball")
    sizes = []
    for controllers in (("traditional", "perceptive"), (PLUG_IN,), ("compensated",)):
        specs = [replace(r, controllers=controllers) for r in runs]
        largest = max(len(b.specs) for b in plan_batches(specs, 1))
        # as many runs as fit in TASK_TARGET_S (the 40 // 4 runs a task at most do not bind)
        assert largest == max(1, math.floor(TASK_TARGET_S / estimated_run_s(specs[0])))
        sizes.append(largest)
    assert sizes[0] > sizes[1] > sizes[2] == 1


def test_estimate_follows_the_steps_and_is_unknown_for_logs(tmp_path: Path):
    a, b = bench_specs(1, 2.0, 50.0)[0], bench_specs(1, 4.0, 50.0)[0]
    # a fixed cost per run, plus a cost per step
    assert estimated_run_s(b) - RUN_COST_S == pytest.approx(2 * (estimated_run_s(a) - RUN_COST_S))
    assert estimated_run_s(a) == pytest.approx(RUN_COST_S + 100 * 2 * STEP_COST_S)
    # a controller stepped in Python costs more than the compiled built-ins (measured:
    # sweep/batch.py), the compensated one more than a plug-in, by name
    slow = replace(a, controllers=("traditional", "compensated", PLUG_IN))
    assert estimated_run_s(slow) == pytest.approx(
        RUN_COST_S + 100 * (STEP_COST_S + COMPENSATED_STEP_COST_S + PLUGIN_STEP_COST_S)
    )
    assert STEP_COST_S < PLUGIN_STEP_COST_S < COMPENSATED_STEP_COST_S
    settings = settings_of(a)
    assert (settings.duration_s, settings.rate_hz) == (2.0, 50.0)
    log = tmp_path / "x.mcap"
    log.write_bytes(b"")
    plan = parse_plan({"logs": [str(log)], "grid": {"seed": [0, 1]}}, tmp_path / "S.toml")
    assert all(math.isinf(estimated_run_s(s)) for s in expand(plan))


def test_a_batch_gives_the_rows_of_its_runs_one_by_one():
    specs = bench_specs(3, 1.0, 50.0)

    def untimed(rows: tuple[SweepRow, ...]) -> tuple[SweepRow, ...]:
        return tuple(replace(row, wall_s=0.0) for row in rows)

    got = run_batch(specs)
    assert len(got) == 3
    assert [untimed(r) for r in got] == [untimed(run_one(s)) for s in specs]


@pytest.mark.slow
def test_plan_size_limit_is_one_line(write_plan: Callable[..., Path], tmp_path: Path):
    text = ('scenario = ["straight-line", "spaceball"]\n[grid]\nseed = { start = 0, stop = 999, '
            "num = 1000 }\nk_b = { start = 1, stop = 9, num = 51 }\n")  # fmt: skip
    plan_path = write_plan(text)
    plan = load_plan(plan_path)
    assert plan_size(plan) == 2 * 1000 * 51 > MAX_RUNS
    with pytest.raises(BadConfigError) as err:
        expand(plan)
    line = (
        f"{plan_path}: 102000 runs (2 sources x 1000 seed x 51 k_b); expected at most "
        f"{MAX_RUNS}: split the sweep into several files, or raise the limit with "
    )
    assert str(err.value) == line + "max_runs"  # the library names the argument
    proc = run_cli("sweep", plan_path, "--out", tmp_path / "o")
    assert proc.returncode == 1
    assert proc.stderr.splitlines() == [f"error: {line}--max-runs"]  # the command its flag
    assert not (tmp_path / "o").exists()
    assert len(expand(plan, max_runs=plan_size(plan))) == plan_size(plan)


@pytest.mark.parametrize(
    ("limit", "message"),
    [("5", "6 runs (1 sources x 6 seed); expected at most 5: split the sweep"),
     ("0", "--max-runs 0: expected an integer >= 1")],
)  # fmt: skip
def test_max_runs_flag(limit: str, message: str, write_plan: Callable[..., Path], tmp_path: Path):
    plan = write_plan('scenario = "straight-line"\n[grid]\nseed = [0, 1, 2, 3, 4, 5]\n')
    result = run_cli("sweep", plan, "--out", tmp_path / "o", "--max-runs", limit, in_process=True)
    assert message in assert_one_line_error(result)
    assert not (tmp_path / "o").exists()


def test_progress_rate_and_time_left():
    spec = bench_specs(1, 1.0, 50.0)[0]
    p = RunProgress(done=6, total=24, failed=1, last=spec, elapsed_s=3.0)
    assert p.runs_per_s == 2.0 and p.eta_s == 9.0
    assert sweep_progress_text(p) == "6/24 runs, 1 failed, 2 runs/s, ETA 0:09"
    slow = RunProgress(done=1, total=1001, failed=0, last=spec, elapsed_s=0.5)
    assert sweep_progress_text(slow).endswith("2 runs/s, ETA 8:20")
    start = RunProgress(done=0, total=5, failed=0, last=spec, elapsed_s=0.0)
    assert math.isnan(start.runs_per_s) and sweep_progress_text(start) == "0/5 runs, 0 failed"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "runs"), [("example", 2000), ("sensitivity", 270), ("compensated", 60)]
)
def test_shipped_plans_expand_check_and_run(name: str, runs: int, tmp_path: Path, client: Client):
    """Each shipped plan as shipped expands and checks; a short version of it (1 s runs at
    50 Hz: the first run and one more per varied parameter) runs on a cluster."""
    path = plan_file(name)
    assert path == BUILTIN_PLANS[name] and path.is_file()
    plan = load_plan(path)
    specs = expand(plan)
    assert len(specs) == runs
    check_plan(plan, specs)
    short_fixed = (*(s for s in plan.fixed if s.name not in ("duration_s", "rate_hz")),
                   Setting("duration_s", 1.0), Setting("rate_hz", 50.0))  # fmt: skip
    short = expand(replace(plan, fixed=short_fixed))
    assert len(short) == runs
    varied = [a.name for a in plan.grid] + [a.name for a in plan.random]
    first = short[0]  # and, for each varied parameter, the first run where it differs
    others = (next(s for s in short if s.value(name) != first.value(name)) for name in varied)
    chosen = tuple(dict.fromkeys((first, *others)))
    store = SweepStore(tmp_path / "out")
    assert run_specs(chosen, store, ClusterOptions(), client=client) == 0
    got = sweep_frame(store.out_dir)
    expected = frame_without_timing(rows_to_table([r for s in chosen for r in run_one(s)]))
    pd.testing.assert_frame_equal(got, expected, check_exact=True)
    assert set(got["status"]) == {"ok"} and set(got["controller"]) == set(plan.controllers)
    assert all(got[name].nunique() > 1 for name in varied)  # the plan's values reached the runs


def test_sensitivity_plan_holds_the_gain_table_of_the_results():
    specs = expand(load_plan(plan_file("sensitivity")))
    diagonal = {(s.source.location, s.value("k_r"), s.value("seed")) for s in specs
                if s.value("k_r") == s.value("k_b") == s.value("k_a")}  # fmt: skip
    assert len(diagonal) == 2 * 3 * 5  # both scenarios, k = 2, 5, 10, seeds 0-4


def test_compensated_plan_draws_the_table_of_the_results_notes():
    """The 12 draws of the shipped plan are the rows of docs/results-notes.md's table."""
    specs = expand(load_plan(plan_file("compensated")))
    assert {s.value("seed") for s in specs} == set(range(5))
    drawn = {tuple(f"{s.value(n):.2f}" for n in ("k_b", "k_a", "tau_b_s", "turning_efficiency"))
             for s in specs}  # fmt: skip
    notes = (DOCS / "results-notes.md").read_text().split("| k_b | k_a |", 1)[1]
    rows = [line.split("|")[1:5] for line in notes.split("\n\n", 1)[0].splitlines()[2:]]
    assert len(rows) == 12 and drawn == {tuple(c.strip() for c in row) for row in rows}


def test_help_names_the_shipped_plans_and_unknown_names_are_one_line(tmp_path: Path):
    proc = run_cli("sweep", "--help")
    assert proc.returncode == 0, proc.stderr
    assert all(name in proc.stdout for name in ("compensated", "example", "sensitivity"))
    proc = run_cli("sweep", "exampel", "--out", tmp_path / "o")
    assert proc.returncode == 1
    assert proc.stderr.splitlines() == [
        "error: exampel: no such file; expected a SWEEP.toml or a shipped plan "
        "(compensated, example, sensitivity)"
    ]


def test_worker_that_cannot_read_a_file_is_one_error(
    write_plan: Callable[..., Path], tmp_path: Path, client: Client
):
    scenario = tmp_path / "mine.toml"
    scenario.write_text('name = "mine"\n[commands]\nkind = "constant"\n'
                        "twist = [0.0, 0.05, 0.0, 0.0, 0.0, 0.0]\n")  # fmt: skip
    plan = write_plan('scenario = "mine.toml"\n[fixed]\nduration_s = 1.0\n[grid]\nseed = [0, 1]\n')
    specs = expand(load_plan(plan))
    assert worker_files(specs) == (str(scenario.resolve()),)
    scenario.unlink()  # here, but not on the workers (as on another machine)
    store = SweepStore(tmp_path / "out")
    with pytest.raises(CoordtoolError) as err:
        run_specs(specs, store, ClusterOptions(), client=client)
    message = str(err.value)
    assert "\n" not in message and message.startswith("worker tcp://")
    assert f"cannot read {scenario.resolve()}; every worker needs" in message
    assert not has_sweep_rows(store.out_dir)


@pytest.mark.slow
def test_progress_bar_on_a_terminal(
    write_plan: Callable[..., Path], tmp_path: Path, cluster: LocalCluster
):
    """stderr a real terminal (a pty): the bar shows runs done, runs/s and the time left."""
    plan = write_plan('scenario = "straight-line"\n[fixed]\nduration_s = 1.0\nrate_hz = 50.0\n'
                      "[grid]\nseed = [0, 1, 2, 3]\n")  # fmt: skip
    leader, follower = pty.openpty()
    env = {**os.environ, "TERM": "xterm-256color", "COLUMNS": "120"}
    env.pop("NO_COLOR", None)
    proc = subprocess.Popen(
        [str(COORDTOOL), "sweep", str(plan), "--out", str(tmp_path / "out"),
         "--scheduler", cluster.scheduler_address],
        stdout=subprocess.PIPE, stderr=follower, env=env, text=True,
    )  # fmt: skip
    os.close(follower)
    screen = b""
    while True:  # until the process closes its end of the terminal
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # EIO: no writer left
            break
        if not chunk:
            break
        screen += chunk
    os.close(leader)
    stdout = proc.communicate(timeout=600)[0]
    assert proc.returncode == 0, screen
    assert "4 runs: 0 already done, 4 run, 0 failed" in stdout
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", screen.decode(errors="replace"))
    assert re.search(r"4/4 runs, 0 failed, [0-9.]+ runs/s, ETA 0:00", text), text
