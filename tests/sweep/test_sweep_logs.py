"""Logs as sweep sources: each run replays the log as `coordtool replay` does."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from coordtool.app.jobs import EventOptions, SimulateOptions, simulate_to_dir
from coordtool.errors import BadConfigError
from coordtool.sweep import expand, load_plan, run_one
from coordtool.sweep.resolve import check_plan


@pytest.fixture(scope="module")
def log_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2 s simulated session written as MCAP (what a robot log looks like to replay)."""
    out = tmp_path_factory.mktemp("sim") / "run"
    simulate_to_dir(SimulateOptions(duration_s=2.0, events=EventOptions(rate_hz=50.0)), out)
    return out / "log.mcap"


def test_log_runs_replay_with_the_swept_values(log_path: Path, write_plan: Callable[..., Path]):
    text = f'logs = ["{log_path}"]\n[fixed]\nrate_hz = 50.0\nblock_start_s = 0.5\n'
    plan_path = write_plan(text + "[grid]\nblock_length_s = [0.0, 0.6]\n")
    plan = load_plan(plan_path)
    specs = expand(plan)
    check_plan(plan, specs)
    rows = {(s.value("block_length_s"), r.controller): r for s in specs for r in run_one(s)}
    assert {c for _, c in rows} == {"traditional", "perceptive", "recorded"}
    assert all(r.status.value == "ok" and r.spec.source.kind.value == "log" for r in rows.values())
    # The swept obstacle changes the replayed controllers, never what the robot recorded.
    free, blocked = rows[(0.0, "traditional")].metrics, rows[(0.6, "traditional")].metrics
    assert free is not None and blocked is not None and free != blocked
    assert rows[(0.0, "recorded")].metrics == rows[(0.6, "recorded")].metrics


def test_duration_cannot_be_swept_for_logs(log_path: Path, write_plan: Callable[..., Path]):
    plan = load_plan(write_plan(f'logs = ["{log_path}"]\n[grid]\nduration_s = [1.0, 2.0]\n'))
    with pytest.raises(BadConfigError, match="duration_s cannot be set with logs"):
        check_plan(plan, expand(plan))
