"""Sweeps on real Dask clusters: equal to one-by-one runs, worker loss, resume, Ctrl-C."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest
from dask.distributed import Client, LocalCluster

from coordtool.sweep import (
    ClusterOptions,
    RunProgress,
    SweepOptions,
    SweepStore,
    expand,
    load_plan,
    read_sweep_table,
    rows_to_table,
    run_one,
    run_specs,
    sweep_to_dir,
)
from coordtool.sweep.batch import plan_batches
from coordtool.sweep.engine import local_cluster
from coordtool.sweep.store import PARTS_DIR
from tests.support.cli import assert_one_line_error, run_cli
from tests.sweep.sweep_helpers import (
    SMALL_PLAN,
    WorkerKiller,
    frame_without_timing,
    sweep_frame,
)

pytestmark = pytest.mark.slow  # a local Dask cluster


def _check_complete(frame: pd.DataFrame, plan_path: Path) -> None:
    """Every run of the plan exactly once: a row per controller if ok, one row if failed."""
    specs = expand(load_plan(plan_path))
    counts = frame.groupby("run_id").size()
    assert set(counts.index) == {s.run_id for s in specs}
    controllers = {s.run_id: sorted(s.controllers) for s in specs}
    for run_id, group in frame.groupby("run_id"):
        if (group["status"] == "ok").all():
            assert sorted(group["controller"]) == controllers[run_id], run_id
        else:
            assert len(group) == 1 and group["status"].iloc[0] == "failed", run_id


def test_local_cluster_rows_equal_one_by_one(
    small_plan: Path, expected_rows: pd.DataFrame, tmp_path: Path
):
    plan = small_plan
    out = tmp_path / "out"
    outcome = sweep_to_dir(SweepOptions(plan, out, ClusterOptions(workers=2)))
    got = sweep_frame(out)
    pd.testing.assert_frame_equal(got, expected_rows, check_exact=True)
    _check_complete(got, plan)
    assert outcome.runs == 16 and outcome.ran == 16 and outcome.rows == len(got)
    # The bad-q runs fail on the worker; they are recorded with their error, not dropped.
    failed = got[got["status"] == "failed"]
    assert outcome.failed == len(failed) == 8
    assert failed["error"].str.contains("3 values, the robot has 7 joints").all()
    assert failed["pos_rms_m"].isna().all() and failed["tau_b_s"].notna().all()
    ok = got[got["status"] == "ok"]
    assert set(ok["tau_b_s"]) == {0.3, 0.9} and set(ok["seed"]) == {0, 1}
    assert (ok["pos_rms_m"] > 0).all() and (ok["steps"] > 0).all()
    assert not (out / PARTS_DIR).exists()
    assert (out / "sweep.toml").read_text() == SMALL_PLAN


def test_resume_skips_done_runs(
    write_plan: Callable[..., Path], tmp_path: Path, cluster: LocalCluster
):
    first = write_plan(SMALL_PLAN.replace('scenario = ["straight-line", "bad-q.toml"]',
                                          'scenario = "straight-line"')
                       .replace("seed = [0, 1]", "seed = [0]"), "first.toml")  # fmt: skip
    full = write_plan(SMALL_PLAN)
    out = tmp_path / "out"
    options = ClusterOptions(scheduler=cluster.scheduler_address)
    done = sweep_to_dir(SweepOptions(first, out, options))
    assert (done.runs, done.ran, done.failed) == (4, 4, 0)
    before = read_sweep_table(out).to_pandas().set_index(["run_id", "controller"])
    with pytest.raises(Exception, match="pass resume to continue"):  # the field, not the flag
        sweep_to_dir(SweepOptions(full, out, options))
    again = sweep_to_dir(SweepOptions(full, out, options, resume=True))
    assert (again.runs, again.skipped, again.ran) == (16, 4, 12)
    after = read_sweep_table(out).to_pandas().set_index(["run_id", "controller"])
    # The first four runs were not run again: their rows (wall time included) are unchanged.
    pd.testing.assert_frame_equal(
        after.loc[before.index], before, check_exact=True, check_dtype=False
    )  # ints turn float beside null rows
    _check_complete(after.reset_index(), full)
    # Failed runs are tried again on resume and replace their old row.
    third = sweep_to_dir(SweepOptions(full, out, options, resume=True))
    assert (third.skipped, third.ran, third.failed) == (8, 8, 8)
    assert len(read_sweep_table(out)) == len(after)


CONTROLLERS_PLAN = """scenario = "straight-line"
{controllers}
[fixed]
duration_s = 1.0
rate_hz = 50.0
[grid]
seed = [0, 1]
"""


def test_resume_with_other_controllers_is_refused(write_plan: Callable[..., Path], tmp_path: Path):
    """Run ids do not cover the controllers: a resume with others would skip the finished
    runs and mix their rows with the new controllers'. It is one error line naming both
    lists, and nothing in the directory changes; the same set (in another order, or as the
    default written out) resumes."""
    first = write_plan(CONTROLLERS_PLAN.format(controllers=""), "first.toml")
    only = write_plan(CONTROLLERS_PLAN.format(controllers='controllers = ["traditional"]'),
                      "only.toml")  # fmt: skip
    same = write_plan(CONTROLLERS_PLAN.format(
        controllers='controllers = ["perceptive", "traditional"]'), "same.toml")  # fmt: skip
    out = tmp_path / "out"
    done = run_cli("sweep", first, "--out", out, "--workers", "1")
    assert done.returncode == 0, done.stderr
    before = read_sweep_table(out).to_pandas()
    assert len(before) == 4 and set(before["controller"]) == {"traditional", "perceptive"}
    copy = out / "sweep.toml"
    line = assert_one_line_error(run_cli("sweep", only, "--out", out, "--workers", "1",
                                         "--resume"))  # fmt: skip
    assert line == (
        f"error: --resume {out}: its runs are of controllers traditional, perceptive "
        f"({copy}), {only} names traditional; expected the same controllers (run ids do "
        "not cover them): choose another --out"
    )
    pd.testing.assert_frame_equal(read_sweep_table(out).to_pandas(), before, check_exact=True)
    assert copy.read_text() == first.read_text() and not (out / PARTS_DIR).exists()
    # The other way round: a sweep of one controller, resumed with the default two.
    narrow = tmp_path / "narrow"
    assert run_cli("sweep", only, "--out", narrow, "--workers", "1").returncode == 0
    assert set(read_sweep_table(narrow).column("controller").to_pylist()) == {"traditional"}
    line = assert_one_line_error(run_cli("sweep", first, "--out", narrow, "--workers", "1",
                                         "--resume"))  # fmt: skip
    assert "controllers traditional (" in line and f"{first} names traditional, perceptive" in line
    # The same controllers resume: every run is already done.
    again = sweep_to_dir(SweepOptions(same, out, ClusterOptions(workers=1), resume=True))
    assert (again.runs, again.skipped, again.ran) == (2, 2, 0)
    pd.testing.assert_frame_equal(read_sweep_table(out).to_pandas(), before, check_exact=True)
    # Rows without the plan copy beside them: which controllers they are of is unknown.
    copy.unlink()
    line = assert_one_line_error(run_cli("sweep", first, "--out", out, "--workers", "1",
                                         "--resume"))  # fmt: skip
    assert line == (
        f"error: --resume {out}: holds sweep rows but no sweep.toml; expected it beside them "
        "(it names the rows' controllers): choose another --out"
    )


def test_interrupt_keeps_finished_rows(
    small_plan: Path, expected_rows: pd.DataFrame, tmp_path: Path, cluster: LocalCluster
):
    plan = small_plan
    out = tmp_path / "out"
    options = ClusterOptions(scheduler=cluster.scheduler_address)

    def interrupt(progress: RunProgress) -> None:
        if progress.done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep_to_dir(SweepOptions(plan, out, options), on_run=interrupt)
    kept = read_sweep_table(out).to_pandas()
    assert kept["run_id"].nunique() == 3 and (out / "sweep.parquet").is_file()
    assert not (out / PARTS_DIR).exists()
    rest = sweep_to_dir(SweepOptions(plan, out, options, resume=True))
    assert rest.ran == 16 - sum(kept.groupby("run_id")["status"].first() == "ok")
    frame = sweep_frame(out)
    _check_complete(frame, plan)
    pd.testing.assert_frame_equal(frame, expected_rows, check_exact=True)


# 24 runs, in 8 tasks of 3; with the compensated controller, whose Python step keeps a run
# long enough that tasks are in progress when the first rows are stored (WorkerKiller)
KILL_PLAN = 'controllers = ["traditional", "perceptive", "compensated"]\n' + SMALL_PLAN.replace(
    "duration_s = 2.0", "duration_s = 4.0"
).replace("seed = [0, 1]", "seed = [0, 1, 2]")


def test_worker_killed_mid_sweep(write_plan: Callable[..., Path], tmp_path: Path):
    """SIGKILL of a busy worker after the first rows are stored: its tasks run again elsewhere,
    every row arrives once, equal to the run made alone. A cluster of its own (the nanny
    restarts the killed worker), so that no other test shares the loss."""
    plan = write_plan(KILL_PLAN)
    specs = expand(load_plan(plan))
    expected = frame_without_timing(rows_to_table([r for s in specs for r in run_one(s)]))
    store = SweepStore(tmp_path / "out")
    options = ClusterOptions(flush_s=0.0)  # every finished task is stored at once
    with local_cluster(2) as cluster, Client(cluster) as client:
        client.wait_for_workers(2)
        killer = WorkerKiller(client, store.out_dir, client.run(os.getpid))
        failed = run_specs(specs, store, options, on_run=killer, client=client)
        pids_after = set(client.run(os.getpid).values())
    assert killer.killed, "the sweep ended before a worker could be killed"
    assert 0 < killer.killed["done"] < len(specs)  # type: ignore[operator]
    assert killer.killed["pid"] not in pids_after
    frame = sweep_frame(store.out_dir)
    _check_complete(frame, plan)
    assert not frame.duplicated(["run_id", "controller"]).any()
    pd.testing.assert_frame_equal(frame, expected, check_exact=True)
    assert failed == 12  # only the bad-q runs; none lost to the dead worker
    batches = {batch.key: batch for batch in plan_batches(specs, workers=2)}
    lost = {s.run_id for key in killer.killed["keys"] for s in batches[key].specs}  # type: ignore[attr-defined]
    assert lost and lost <= set(frame["run_id"])  # the killed worker's runs arrived
