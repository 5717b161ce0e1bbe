"""Figures of a run with more than two controllers: one panel each, the palette's colours."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordtool.core.control import (
    CONTROLLERS,
    DEFAULT_CONTROLLERS,
    PERCEPTIVE,
    NamedController,
    colours,
    title_of,
)
from coordtool.report import load_run
from coordtool.report.figures import error_figure, progress_figure
from coordtool.results.directory import run, write_result_dir
from coordtool.scenarios import build_inputs, load_scenario


class PerceptiveTwin(CONTROLLERS[PERCEPTIVE]):  # type: ignore[misc, valid-type]
    """A plug-in that plans by progress: the perceptive controller under its own name."""


@pytest.fixture(scope="module")
def three(robot, tmp_path_factory) -> Path:
    scenario = load_scenario("straight-line")
    inputs = build_inputs(scenario, robot, duration_s=3.0)
    chosen = (*DEFAULT_CONTROLLERS, NamedController("twin", PerceptiveTwin))
    result = run(robot, scenario.plant, scenario.controller, inputs, controllers=chosen)
    out = tmp_path_factory.mktemp("three") / "run"
    write_result_dir(result, out)
    return out


def test_progress_has_a_panel_per_controller_that_plans_by_progress(three):
    loaded = load_run(three)
    fig = progress_figure(loaded)
    assert fig is not None
    colour = colours(loaded.controllers)
    shown = [ax.get_title(loc="left") for ax in fig.axes]
    assert shown == [title_of(PERCEPTIVE), title_of("twin")]
    assert len({colour[n] for n in loaded.controllers}) == 3


def test_error_figure_has_a_block_per_controller(three):
    loaded = load_run(three)
    titles = [ax.get_title(loc="left") for ax in error_figure(loaded).axes]
    assert [t for t in titles if t] == [title_of(n) for n in loaded.controllers]
