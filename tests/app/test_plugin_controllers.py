"""A controller written outside the package (tests/support/plugin_controller.py), named as
module:Class or by a real installed entry point, through simulate, replay, report, sweep."""

from __future__ import annotations

import json
import os
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

from coordtool.core.control import (
    BASELINE,
    DEFAULT_CONTROLLERS,
    RECORDED,
    NamedController,
    colours,
    title_of,
)
from coordtool.core.loop import SimInputs, run_controller
from coordtool.core.trace import StepArrays
from coordtool.report import build_page, load_run
from coordtool.report.figures import commands_figure, contour_lag_figure, error_figure
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.sweep import load_sweep
from coordtool.sweep.figures import distribution_figure
from tests.settings.test_controllers import write_distribution
from tests.support.cli import assert_one_line_error, run_cli
from tests.support.plugin_controller import StiffTracker

REPO = Path(__file__).parents[2]
PLUGIN = "tests.support.plugin_controller:StiffTracker"
NAME = "stiff_tracker"  # what its results are called (its class name in snake_case)
ENTRY = "stiff"  # its name as an entry point
SAMPLE_LOG = REPO / "sample_logs" / "spaceball.mcap"


class SameAsBaseline(StiffTracker):
    GAIN = 1.0


def _inputs(robot) -> tuple[SimInputs, object]:
    scenario = load_scenario("straight-line")
    return build_inputs(scenario, robot, duration_s=3.0, seed=2), scenario


def test_a_plug_in_runs_in_the_loop_exactly_as_a_built_in(robot):
    """With its gain at 1 the plug-in is eq. 11-12 itself: its trace is the built-in's."""
    inputs, scenario = _inputs(robot)
    args = (robot, scenario.plant, scenario.controller, inputs)
    built_in = run_controller(BASELINE, *args)
    plug_in = run_controller(NamedController("same", SameAsBaseline), *args)
    stiff = run_controller(NamedController(NAME, StiffTracker), *args)
    assert (plug_in.controller, plug_in.steps) == ("same", built_in.steps)
    for f in fields(StepArrays):
        np.testing.assert_array_equal(getattr(plug_in, f.name), getattr(built_in, f.name))
    # three times the gain k_r: a smaller error to the same r^d(t)
    rms = [float(np.sqrt(np.mean(t.e_pos**2))) for t in (built_in, stiff)]
    assert rms[1] < 0.6 * rms[0], rms


def test_a_plug_in_without_a_desired_path_is_one_line(tmp_path):
    result = run_cli(
        "simulate", "--duration", "1", "--controllers", "tests.support.plugin_controller:NoPath",
        "--out", tmp_path / "out", in_process=True,
    )  # fmt: skip
    assert_one_line_error(result, "controller 'no_path': its desired is NoneType", "DesiredPath")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["simulate", "replay"])
def test_a_bad_controllers_flag_is_one_line(command, tmp_path):
    head = ("replay", SAMPLE_LOG) if command == "replay" else ("simulate",)
    result = run_cli(
        *head, "--controllers", f"traditional,{PLUGIN}X", "--out", tmp_path / "out",
        in_process=True,
    )  # fmt: skip
    assert_one_line_error(result, f"--controllers '{PLUGIN}X': ", "has no 'StiffTrackerX'")
    assert not (tmp_path / "out").exists()


def test_a_bad_sweep_controllers_key_is_one_line(tmp_path):
    plan = tmp_path / "SWEEP.toml"
    plan.write_text('scenario = "straight-line"\ncontrollers = ["traditional", "nope"]\n')
    result = run_cli("sweep", plan, "--out", tmp_path / "out", in_process=True)
    assert_one_line_error(result, f"{plan}: controllers 'nope': unknown controller")
    plan.write_text('scenario = "straight-line"\ncontrollers = []\n')
    result = run_cli("sweep", plan, "--out", tmp_path / "out", in_process=True)
    assert_one_line_error(result, f"{plan}: controllers = []: expected a name")


@pytest.fixture(scope="module")
def env(tmp_path_factory) -> dict[str, str]:
    """PYTHONPATH: the tests (the plug-in module) and a real installed distribution that
    names the plug-in as entry point ENTRY."""
    dist = write_distribution(tmp_path_factory.mktemp("site"), {ENTRY: PLUGIN})
    return {"PYTHONPATH": os.pathsep.join([str(REPO), str(dist)])}


@pytest.fixture(scope="module")
def simulated(tmp_path_factory, env) -> Path:
    out = tmp_path_factory.mktemp("sim") / "run"
    names = ",".join([*DEFAULT_CONTROLLERS, PLUGIN])
    result = run_cli("simulate", "--duration", "3", "--controllers", names, "--out", out, env=env)
    assert result.returncode == 0, result.stderr
    assert NAME in result.stdout  # the metrics table has its column
    return out


@pytest.fixture(scope="module")
def replayed(tmp_path_factory, env) -> Path:
    out = tmp_path_factory.mktemp("replay") / "run"
    result = run_cli(
        "replay", SAMPLE_LOG, "--rate", "50", "--controllers", f"{ENTRY},{BASELINE}",
        "--out", out, env=env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    return out


def _topics(path: Path) -> set[str]:
    with path.open("rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    assert summary is not None
    return {c.topic for c in summary.channels.values()}


@pytest.mark.slow
def test_simulate_writes_every_file_for_the_plug_in(simulated):
    doc = json.loads((simulated / "metrics.json").read_text())
    assert list(doc["controllers"]) == [*DEFAULT_CONTROLLERS, NAME]  # the order named
    assert doc["controllers"][NAME]["reference"] == StiffTracker.reference
    frame = pd.read_parquet(simulated / "timeseries.parquet")
    counts = frame.groupby("controller", observed=True).size().to_dict()
    assert counts == {n: doc["controllers"][n]["steps"] for n in doc["controllers"]}
    topics = _topics(simulated / "log.mcap")
    for name in (*DEFAULT_CONTROLLERS, NAME):
        assert {f"/{name}/joint_states", f"/{name}/odom", f"/{name}/ee_pose"} <= topics


@pytest.mark.slow
def test_replay_runs_the_entry_point_beside_the_baseline(replayed):
    doc = json.loads((replayed / "metrics.json").read_text())
    assert list(doc["controllers"]) == [ENTRY, BASELINE, RECORDED]
    run = load_run(replayed)
    assert run.controllers == (BASELINE, ENTRY, RECORDED)  # built-ins first, recorded last
    assert f"/{ENTRY}/odom" in _topics(replayed / "log.mcap")


@pytest.mark.slow
def test_the_report_draws_the_plug_ins_beside_the_built_ins(simulated, replayed, tmp_path):
    html = tmp_path / "report.html"
    result = run_cli("report", simulated, replayed, "--html", html)
    assert result.returncode == 0, result.stderr
    text = html.read_text()
    for name in (NAME, ENTRY):
        assert f"{title_of(name)}, own reference r^d(t)" in text  # its metrics column
        words = name.replace("_", " ")
        assert f"{words[:1].upper()}{words[1:]} against {BASELINE}: contour error RMS" in text
    run = load_run(simulated)
    colour = colours(run.controllers)
    assert len(set(colour.values())) == 3
    for build in (error_figure, commands_figure):
        titles = [ax.get_title(loc="left") for ax in build(run).axes]
        assert titles.count(title_of(NAME)) == 1, titles
    lines = contour_lag_figure(run).axes[0].get_lines()
    assert [(ln.get_label(), ln.get_color()) for ln in lines if ln.get_label()[0] != "_"] == [
        (title_of(n), colour[n]) for n in run.controllers
    ]
    page = build_page([run, load_run(replayed)])
    assert page.html.count(title_of(NAME)) >= 3


@pytest.mark.slow
def test_a_sweep_runs_the_plug_in_on_its_workers(tmp_path, env):
    plan = tmp_path / "SWEEP.toml"
    plan.write_text(
        f'scenario = "straight-line"\ncontrollers = ["{BASELINE}", "{PLUGIN}"]\n'
        "[fixed]\nduration_s = 2.0\nrate_hz = 50.0\n[grid]\ntau_b_s = [0.3, 0.9]\n"
    )
    out = tmp_path / "sweep"
    result = run_cli("sweep", plan, "--out", out, "--workers", "1", env=env)
    assert result.returncode == 0, result.stderr
    summary = load_sweep(out)
    assert summary.ok_runs == 2 and not summary.failed
    assert set(summary.controllers) == {BASELINE, NAME}
    rows = summary.rows.pivot_table(index="run_id", columns="controller", values="pos_rms_m")
    assert (rows[NAME] < rows[BASELINE]).all()  # the stiffer gain, in every run
    ticks = [t.get_text() for t in distribution_figure(summary).axes[0].get_xticklabels()]
    assert set(ticks) == {BASELINE, NAME}
    html = tmp_path / "sweep.html"
    assert run_cli("report", out, "--html", html).returncode == 0
    assert f"The {NAME} controller has the lower pos_rms_m in 2 of 2" in html.read_text()


def test_the_worked_example_of_the_docs_is_this_plug_in():
    doc = (REPO / "docs" / "controllers.md").read_text()
    block = doc.split("## A worked example", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    source = (REPO / "tests" / "support" / "plugin_controller.py").read_text()
    assert "class StiffTracker:" in block and block.strip() in source
