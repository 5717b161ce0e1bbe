"""Eq. 13-16: the plan indexed by s, holds, and s* = min(s_b, s_a)."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.commands import CommandStream, InitialState
from coordtool.core.control import MotionPlan, TraditionalController
from coordtool.core.loop import SimInputs, run_controller
from coordtool.core.plant import Plant
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.state import Measurement

MOVE = np.array([0.05, 0.06, 0.0, 0.0, 0.0, 0.1])
HOLD = np.zeros(6)


def _start(robot) -> Measurement:
    return Measurement(base=np.zeros(3), d_b=0.0, q=robot.home.copy())


def test_hold_collapses_to_one_point_whose_velocity_is_the_resumption(robot):
    plan = MotionPlan(robot, ControllerSettings(), _start(robot), 0.0)
    for _ in range(30):
        plan.extend(MOVE, 0.01)
    n = len(plan)
    last = plan.at(plan.desired.length)
    assert np.all(last.rdot_b == 0) and np.all(last.twist_a == 0) and np.all(last.u_a == 0)
    for _ in range(50):
        plan.extend(HOLD, 0.01)
    assert len(plan) == n
    hold_point = plan.at(plan.desired.length)
    assert np.all(hold_point.rdot_b == 0)  # the plan's last point is at rest
    plan.extend(MOVE * 2, 0.01)
    resumed = plan.at(plan.table.base_line.s[n - 1])
    assert resumed.k == n - 1
    assert np.linalg.norm(resumed.rdot_b) > 0 and np.linalg.norm(resumed.twist_a) > 0
    # it is the velocity of the first step after the hold, not of the hold
    assert len(plan) == n + 1


def test_plan_is_the_nominal_controller_on_the_ideal_robot(robot):
    """Eq. 13-14: the plan's base and arm equal a traditional run on the ideal plant."""
    settings = ControllerSettings()
    plan = MotionPlan(robot, settings, _start(robot), 0.0)
    ctrl = TraditionalController(robot, settings, _start(robot), 0.0)
    plant = Plant(robot, PlantSettings(ideal=True), np.zeros(3), robot.home, 0.01, seed=0)
    for k in range(300):
        twist = MOVE if (k // 50) % 2 == 0 else MOVE[[1, 0, 2, 3, 4, 5]] * -1
        plan.extend(twist, 0.01)
        out = ctrl.step(twist, plant.measure(), 0.01)
        plant.step(out.u, False, False)
    d_b, theta = plan.at(plan.desired.length).r_b
    assert d_b == pytest.approx(plant.d_b, abs=1e-9)
    assert theta == pytest.approx(plant.base[2], abs=1e-9)
    T_plan_arm = plan.at(plan.desired.length)
    assert np.allclose(T_plan_arm.p_a, robot.arm(plant.q).T_arm_ee[:3, 3], atol=1e-9)


def test_s_star_is_the_smaller_of_s_b_and_s_a_at_every_step(robot):
    cmd = CommandStream(np.array([0.0, 1.0, 1.5]), np.array([MOVE, HOLD, MOVE]), 3.0)
    inputs = SimInputs(
        "t", "test", cmd, InitialState(np.zeros(3), robot.home), rate_hz=50.0, tail_max_s=2.0
    )
    tr = run_controller("perceptive", robot, PlantSettings(), ControllerSettings(), inputs)
    assert np.array_equal(tr.s_star, np.minimum(tr.s_b, tr.s_a))
    assert np.all(np.isfinite(tr.s_star))
    trad = run_controller("traditional", robot, PlantSettings(), ControllerSettings(), inputs)
    assert np.all(np.isnan(trad.s_star))


@pytest.fixture(scope="module")
def long_run(robot):
    """Five minutes of the spaceball session under the perceptive controller."""
    from coordtool.core.loop import ClosedLoop
    from coordtool.scenarios import build_inputs, load_scenario

    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=300.0)
    t = inputs.commands.t_start_s + np.arange(30_000) * inputs.dt_s
    loop = ClosedLoop(
        "perceptive", robot, scenario.plant, scenario.controller, inputs.initial,
        float(t[0]), inputs.dt_s, 0, capacity=len(t),
    )  # fmt: skip
    plan = loop.controller.plan
    q_plan = []  # the plan's newest joints, step by step
    for twist in inputs.commands.sample(t):
        loop.step(twist, False, False)
        q_plan.append(plan.at(plan.desired.length).q_a.copy())
    return loop, np.array(q_plan)


@pytest.mark.slow
def test_a_long_run_keeps_only_the_nodes_a_window_can_reach(long_run):
    """Memory follows the span in use, not the session: released nodes are reused."""
    loop, _ = long_run
    plan = loop.controller.plan
    assert len(plan) > 20_000  # nodes made over the session
    for line in (plan.table.base_line, plan.table.arm_line, plan.desired.polyline):
        assert line.start > 0 and line.capacity <= 0.75 * len(line)


@pytest.mark.slow
def test_the_plan_stays_within_the_joint_limits_and_s_star_keeps_going(long_run, robot):
    """A plan beyond a joint limit stops s_a for good: this session did so after 90 s."""
    loop, q_plan = long_run
    assert (q_plan >= robot.q_min).all() and (q_plan <= robot.q_max).all()
    plan = loop.controller.plan
    lo, hi = plan.table.base_line.s[0], plan.desired.length
    for s in np.linspace(lo, hi, 500):
        point = plan.at(s)  # the velocities the plan leaves each node with are reachable
        assert (np.abs(point.u_a) <= robot.qd_max * (1 + 1e-12)).all()
        wheels = robot.J_bu_inv @ point.rdot_b
        assert np.abs(wheels).max() <= robot.wheel_speed_limit * (1 + 1e-12)
    s_star = loop.trace().s_star
    gains = s_star[2000::2000] - s_star[:-2000:2000]  # progress over each 20 s
    assert gains.min() > 0.2, gains


def test_a_plan_of_one_node_is_at_rest_there(robot):
    """Before the first motion the plan has one node; nothing past it is read."""
    plan = MotionPlan(robot, ControllerSettings(), _start(robot), 0.0)
    for s in (0.0, 1e-13, 1.0):
        point = plan.at(s)
        assert point.k == 0 and point.alpha == 0.0 and point.sdot == 0.0
        assert not point.rdot_b.any() and not point.twist_a.any() and not point.u_a.any()
