"""Errors against the time-based reference r^d(t), the same for every entry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.metrics import METRIC_NAMES, METRIC_REFERENCES, time_errors, time_reference
from coordtool.core.metrics.reference import rotations_from_rpy as rotations
from coordtool.results.directory import run
from coordtool.results.metrics_file import metrics_document
from coordtool.scenarios import build_inputs, load_scenario


@pytest.fixture(scope="module")
def straight(robot):
    scenario = load_scenario("straight-line")
    inputs = build_inputs(scenario, robot, duration_s=8.0)
    return run(robot, scenario.plant, scenario.controller, inputs)


def test_rotations_of_rpy_are_pinocchios():
    rng = np.random.default_rng(0)
    rpy = rng.uniform(-3, 3, (20, 3))
    expected = np.stack([pin.rpy.rpyToMatrix(*r) for r in rpy])
    np.testing.assert_allclose(rotations(rpy), expected, atol=1e-12)


def test_the_traditional_controllers_own_errors_are_its_time_errors(straight, robot):
    trad = next(t for t in straight.traces if t.controller == "traditional")
    ref = time_reference(robot, straight.control, straight.inputs, trad.steps)
    e_pos, e_yaw, e_rot = time_errors(trad, ref)
    np.testing.assert_allclose(e_pos, trad.e_pos, atol=1e-9)
    np.testing.assert_allclose(e_yaw, trad.e_yaw, atol=1e-9)
    np.testing.assert_allclose(e_rot, trad.e_rot, atol=1e-6)  # arccos near 0 loses digits
    m = straight.metrics["traditional"]
    assert m.time_pos_rms_m == pytest.approx(m.pos_rms_m, rel=1e-9)
    assert m.time_yaw_max_rad == pytest.approx(m.yaw_max_rad, rel=1e-9)


def test_the_perceptive_controller_waits_behind_r_d_t_during_the_block(straight):
    m = straight.metrics["perceptive"]
    # it tracks r^d(s*) closely, but r^d(t) goes on while the base is blocked
    assert m.time_pos_max_m > 5 * m.pos_max_m
    assert m.time_pos_rms_m > m.pos_rms_m


def test_every_error_metric_names_its_reference():
    errors = [n for n in METRIC_NAMES if n.split("_")[0] in ("pos", "yaw", "rot", "time")]
    errors += ["contour_rms_m", "contour_max_m", "lag_max_s"]
    assert set(errors) == set(METRIC_REFERENCES)
    assert all("r^d(t)" in METRIC_REFERENCES[n] for n in errors if n.startswith("time_"))


def test_metrics_json_names_each_entrys_reference(straight):
    doc = metrics_document(straight)
    assert doc["controllers"]["traditional"]["reference"] == "r^d(t)"
    assert doc["controllers"]["perceptive"]["reference"] == "r^d(s*)"
    assert doc["error_references"]["time_pos_rms_m"].startswith("r^d(t)")
