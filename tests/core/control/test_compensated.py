"""The compensated controller's equations (theory.md C3-C7) against independent computations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.commands import InitialState
from coordtool.core.control import CONTROLLERS, CompensatedController
from coordtool.core.control.compensation import (
    BasePoses,
    CatchUpSettings,
    base_transform,
    corrected_arm_pose,
    next_lead,
    pose_error,
    saturate_whole,
    twist_between,
)
from coordtool.core.loop import ClosedLoop
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.state import Measurement
from coordtool.errors import BadConfigError
from tests.core.control.laws import eq_11, rotation


def test_it_is_a_built_in_controller():
    assert CONTROLLERS["compensated"] is CompensatedController


def test_whole_vector_saturation_keeps_the_direction_and_every_limit():
    """C6: one factor for all of u; every |u_i| within its limit, the largest at it."""
    rng = np.random.default_rng(1)
    limits = np.concatenate((np.full(2, 8.0), np.full(7, 2.0)))
    for _ in range(500):
        u = rng.normal(size=9) * rng.choice([0.1, 1.0, 5.0, 50.0])
        out, factor = saturate_whole(u, limits)
        assert np.all(np.abs(out) <= limits * (1 + 1e-12))
        ratio = np.max(np.abs(u) / limits)
        if ratio <= 1.0:
            assert factor == 1.0 and np.array_equal(out, u)
        else:
            # parallel to u (the cross terms of a rank-one matrix vanish), shorter by factor
            assert np.allclose(np.outer(out, u) - np.outer(u, out), 0.0, atol=1e-12 * ratio)
            assert np.isclose(np.linalg.norm(out), factor * np.linalg.norm(u))
            assert np.isclose(np.max(np.abs(out) / limits), 1.0)  # as little as needed
    # element-wise clipping would turn the end-effector twist J u; one factor does not
    J = rng.normal(size=(6, 9))
    u = np.array([20.0, -3.0, 1.0, 0.5, -4.0, 0.1, 0.2, 3.0, -0.3])
    out, _ = saturate_whole(u, limits)
    clipped = np.clip(u, -limits, limits)
    cos = lambda a, b: a @ b / np.linalg.norm(a) / np.linalg.norm(b)  # noqa: E731
    assert np.isclose(cos(J @ out, J @ u), 1.0)
    assert cos(J @ clipped, J @ u) < 0.99


def test_the_lead_is_bounded_never_beyond_the_operator_and_changes_at_a_bounded_rate():
    """C5: 0 <= l <= min(lead_max, s_op - s*), |l_k - l_(k-1)| <= |change|."""
    rng = np.random.default_rng(2)
    lead_max, rate_dt = 0.05, 0.001
    lead = 0.0
    for _ in range(5000):
        s_star = rng.uniform(0, 1)
        s_op = s_star + rng.choice([-0.01, 0.0, 0.002, 0.03, 0.2]) * rng.uniform()
        change = rng.choice([-rate_dt, 0.0, rate_dt])
        new = next_lead(lead, s_op, s_star, lead_max, change)
        assert 0.0 <= new <= lead_max
        assert new <= max(0.0, s_op - s_star) + 1e-15
        assert new <= max(0.0, lead + change) + 1e-15  # never more than the change allows
        if change == 0.0:  # standing still: the lead does not grow (no windup)
            assert new <= lead
        assert new == max(0.0, min(lead_max, s_op - s_star, lead + change))
        lead = new
    # a robot caught up with the operator has no lead: the reference is r^d(s*)
    assert next_lead(0.02, 0.5, 0.5, lead_max, rate_dt) == 0.0
    # from zero, the lead needs lead_max / rate_dt steps of motion to reach its bound
    leads = [0.0]
    for _ in range(100):
        leads.append(next_lead(leads[-1], 10.0, 0.0, lead_max, rate_dt))
    assert np.isclose(leads[-1], lead_max)
    assert np.allclose(leads[:51], np.arange(51) * rate_dt)  # lead_max / rate_dt = 50 steps
    assert next_lead(0.03, 10.0, 0.0, lead_max, -rate_dt) == pytest.approx(0.029)


def test_catch_up_settings_reject_bad_values():
    with pytest.raises(BadConfigError, match="lead_max_m"):
        CatchUpSettings(lead_max_m=-1.0)
    with pytest.raises(BadConfigError, match="lead_rate_mps"):
        CatchUpSettings(lead_rate_mps=float("nan"))


def test_base_transform_and_corrected_arm_pose_against_the_robots_fk(robot):
    """C3: the corrected arm pose puts the end-effector where it is, from the planned base."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = robot.home + rng.normal(scale=0.2, size=robot.n_joints)
        base_meas = rng.normal(size=3)
        base_plan = base_meas + rng.normal(scale=[0.02, 0.02, 0.05])
        T_arm = robot.arm(q).T_arm_ee
        fk = robot.fk(base_meas, q)  # the robot's own forward kinematics (eq. 2)
        assert np.allclose(base_transform(base_meas) @ robot.T_base_arm @ T_arm, fk)
        T = corrected_arm_pose(base_plan, base_meas, robot.T_base_arm, T_arm)
        assert np.allclose(base_transform(base_plan) @ robot.T_base_arm @ T, fk, atol=1e-12)
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
        # with the base on its plan there is nothing to remove
        same = corrected_arm_pose(base_meas, base_meas, robot.T_base_arm, T_arm)
        assert np.allclose(same, T_arm, atol=1e-12)


def test_twist_between_is_the_constant_twist_that_integrates_to_the_pose():
    """C4: p1 = p0 + v dt and R1 = exp3(w dt) R0 (the convention of the operator's twists)."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        v, w, dt = rng.normal(size=3), rng.normal(size=3), rng.uniform(0.001, 0.5)
        p0, R0 = rng.normal(size=3), rotation(rng)
        p1, R1 = p0 + v * dt, pin.exp3(w * dt) @ R0
        assert np.allclose(twist_between(p0, R0, p1, R1, dt), np.r_[v, w], atol=1e-9)
        assert np.allclose(pose_error(p1, R1, p0, R0), np.r_[v, w] * dt, atol=1e-9)


def test_base_poses_interpolate_and_release():
    poses = BasePoses(capacity=4)
    for k in range(3000):
        poses.append(np.array([k, 2.0 * k, -0.001 * k]))
    assert len(poses) == 3000
    assert np.allclose(poses.at(10, 0.25), [10.25, 20.5, -0.01025])
    assert np.allclose(poses.at(2999, 0.5), [2999, 5998, -2.999])  # the last node is held
    poses.release_before(2500)
    assert np.allclose(poses.at(2600, 0.0), [2600, 5200, -2.6])
    with pytest.raises(IndexError, match="node 10"):
        poses.at(10, 0.0)
    poses.append(np.zeros(3))
    assert len(poses) == 3001 and np.allclose(poses.at(3000, 0.0), 0.0)


def _blocked_base_loop(robot, name: str, offset: np.ndarray) -> tuple[ClosedLoop, np.ndarray]:
    """A loop whose base sits off its plan by `offset` (x, y, theta) and cannot move."""
    loop = ClosedLoop(
        name, robot, PlantSettings(), ControllerSettings(),
        InitialState(np.zeros(3), robot.home.copy()), 0.0, 0.01, 0,
    )  # fmt: skip
    T0 = robot.fk(np.zeros(3), robot.home)
    loop.plant.base[:] = offset  # in place: the plant integrates this array
    loop.meas = loop.plant.measure()
    return loop, T0


@pytest.mark.parametrize("name", ["perceptive", "compensated"])
def test_the_arm_compensates_a_base_that_is_off_its_plan(robot, name):
    """C4: base 10 mm and 20 mrad off its plan, blocked, the operator holding.

    The compensated arm brings the end-effector back to the desired pose (a first-order
    decay at k_a through the arm's 0.02 s lag); the perceptive arm tracks its own plan in
    the arm frame and leaves the base's error in the end-effector (about the heading
    error times the 0.8 m lever).
    """
    offset = np.array([0.0, 0.01, 0.02])
    loop, T0 = _blocked_base_loop(robot, name, offset)
    e0 = np.linalg.norm(robot.fk(loop.plant.base, loop.plant.q)[:3, 3] - T0[:3, 3])
    for _ in range(100):
        loop.step(np.zeros(6), True, False)
    T = robot.fk(loop.plant.base, loop.plant.q)
    e = np.linalg.norm(T[:3, 3] - T0[:3, 3])
    assert e0 > 0.02
    if name == "compensated":
        assert e < 0.02 * e0  # e^(-5) = 0.0067 after 1 s at k_a = 5
        assert np.linalg.norm(pin.log3(T0[:3, :3] @ T[:3, :3].T)) < 0.02 * offset[2]
        assert loop.controller.lead_m == 0.0  # nothing moved: no catch-up
    else:
        assert e > 0.9 * e0


def test_the_arm_command_resolves_its_task_twist_through_eq_11(robot):
    """C4 through eq. 11: the arm's command is J_a^+ xdot + (I - J_a^+ J_a) u0 (numpy)."""
    seen = []

    class Spy(CompensatedController):
        def _resolve_arm(self, J_a, xdot, u0):
            u = super()._resolve_arm(J_a, xdot, u0)
            seen.append((J_a.copy(), xdot.copy(), u0.copy(), u.copy()))
            return u

    settings = dataclasses.replace(ControllerSettings(), w_joints=4.0)  # weighted too
    for st in (ControllerSettings(), settings):
        meas = Measurement(np.zeros(3), 0.0, robot.home.copy())
        ctrl = Spy(robot, st, meas, 0.0)
        rng = np.random.default_rng(5)
        for _ in range(30):
            twist = np.r_[rng.normal(scale=0.05, size=3), rng.normal(scale=0.1, size=3)]
            ctrl.step(twist, meas, 0.01)
        J, xdot, u0, u = seen[-1]
        W_inv_half = np.full(robot.n_joints, st.w_joints**-0.5)
        Js = J * W_inv_half
        expected = W_inv_half * eq_11(Js, xdot, u0 / W_inv_half, st.damping)
        assert np.allclose(u, expected, atol=1e-10)
