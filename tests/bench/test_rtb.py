"""The Robotics Toolbox comparison's loop tracks its goal; without the toolbox, the reason."""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest

from coordtool.bench.rtb import TARGET, RtbStep, resolved_rate, rtb_figures, rtb_row, rtb_step
from coordtool.core.kinematics import MobileManipulator


class _Pose:
    def __init__(self, T: np.ndarray) -> None:
        self.A = T


class _StandIn:
    """The shipped arm behind the Robotics Toolbox's names (fkine, jacob0, jacobm), so the
    loop is checked where the toolbox is not installed (it is a benchmark-only extra)."""

    def __init__(self, robot: MobileManipulator) -> None:
        self.robot, self.n = robot, robot.n_joints

    def fkine(self, q: np.ndarray) -> _Pose:
        return _Pose(self.robot.arm(q).T_arm_ee)

    def jacob0(self, q: np.ndarray) -> np.ndarray:
        return self.robot.arm(q).J_a  # world-aligned at the end-effector, as jacob0

    def jacobm(self, *, J: np.ndarray) -> np.ndarray:
        return self.robot.manipulability_gradient(J)[1][:, None]


def _servo(Te: np.ndarray, goal: np.ndarray, gain: float) -> tuple[np.ndarray, bool]:
    """p_servo's angle-axis error, world-aligned, times gain."""
    e = np.concatenate([goal[:3, 3] - Te[:3, 3], pin.log3(goal[:3, :3] @ Te[:3, :3].T)])
    return gain * e, bool(np.abs(e).sum() < 0.1)


def test_the_loop_tracks_a_moving_goal_and_its_null_space_raises_manipulability(robot):
    arm = _StandIn(robot)
    start = robot.arm(robot.home).T_arm_ee[:3, 3]
    q, error = resolved_rate(arm, _servo, robot.home, steps=100)  # 0.1 m along x
    assert error < 1e-3  # behind a goal moving at 0.1 m/s, by gain and damping only
    goal = start + np.array([0.099, 0.0, 0.0])
    np.testing.assert_allclose(robot.arm(q).T_arm_ee[:3, 3], goal, atol=1e-3)
    q0, error0 = resolved_rate(arm, _servo, robot.home, steps=100, k_null=0.0)
    assert error0 < 1e-3
    w = [robot.manipulability(robot.arm(x).J_a) for x in (q0, q)]
    assert w[1] > w[0]  # the gradient in the null space: more manipulability, same track


def test_without_the_toolbox_the_figure_is_the_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "roboticstoolbox", None)  # as if not installed
    figure = rtb_step(steps=5, repeats=1)
    assert figure.s_per_step is None and figure.version == ""
    assert figure.unavailable.startswith(("ImportError", "ModuleNotFoundError"))
    assert "roboticstoolbox" in figure.unavailable and "\n" not in figure.unavailable


def test_the_toolbox_loop_where_it_is_installed_else_the_reason():
    """`make bench` installs it (the bench extra); the tests' venv may not have it."""
    figure = rtb_step(steps=30, repeats=1)
    if figure.unavailable:
        assert "roboticstoolbox" in figure.unavailable
    else:
        assert figure.s_per_step is not None and figure.s_per_step > 0
        assert figure.final_error_m < 2e-3 and figure.version


def test_the_figures_are_ratios_of_one_run_and_the_row_says_them():
    steps = {"traditional": {"us_per_step": 20.0}, "perceptive": {"us_per_step": 40.0}}
    fig = rtb_figures(RtbStep(200e-6, 3000, 1e-4, "1.5.0", ""), 10e-6, steps)
    assert fig["ratio_to_floor"] == pytest.approx(20.0)
    assert fig["over_ours"] == pytest.approx({"traditional": 10.0, "perceptive": 5.0})
    assert fig["target_over_ours"] == TARGET and fig["load_1min"] >= 0
    name, value = rtb_row(fig)
    assert "1.5.0" in name and "traditional 10.0x faster, perceptive 5.0x faster" in value
    assert "20.00x floor" in value and "load" in value


def test_without_the_toolbox_the_row_gives_the_reason_and_keeps_the_floor(monkeypatch):
    monkeypatch.setitem(sys.modules, "roboticstoolbox", None)
    fig = rtb_figures(rtb_step(steps=5, repeats=1), 10e-6, {"traditional": {"us_per_step": 1.0}})
    assert "us_per_step" not in fig and "over_ours" not in fig
    _, value = rtb_row(fig)
    assert value.startswith("not run: ") and "roboticstoolbox-python" in value


def test_in_another_interpreter_the_loop_runs_there_and_reports_back(tmp_path):
    """make bench runs it in .venv-rtb: here the tests' own Python, without the toolbox,
    as that separate process, and a missing interpreter: each a one-line reason."""
    figure = rtb_step(steps=5, repeats=1, python=sys.executable)
    if figure.unavailable:  # the tests' venv has no toolbox: the child's import error
        assert figure.unavailable.startswith(("ImportError", "ModuleNotFoundError"))
        assert "roboticstoolbox" in figure.unavailable and "\n" not in figure.unavailable
    else:
        assert figure.s_per_step is not None and figure.final_error_m < 2e-3
    missing = rtb_step(steps=5, repeats=1, python=str(tmp_path / "no-python"))
    assert missing.s_per_step is None and "no-python" in missing.unavailable
    assert "\n" not in missing.unavailable
