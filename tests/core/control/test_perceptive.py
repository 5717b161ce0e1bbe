"""Eq. 16 against numpy, and the arm's null-space pull to the plan's posture (beyond it)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.commands import InitialState
from coordtool.core.control.perceptive import PerceptiveController
from coordtool.core.loop import ClosedLoop
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.state import Measurement
from tests.core.control.laws import eq_11


@pytest.mark.parametrize("k_posture", [0.0, 5.0])
def test_an_arm_off_the_plans_posture_returns_to_it_in_the_null_space(robot, k_posture):
    """Same end-effector pose, another posture: only the pull brings the joints back.

    Over an hour of spaceball commands the joints drifted this way until joint 7 stopped
    at a limit the plan avoided, and s* stopped for good at 14 minutes.
    """
    settings = dataclasses.replace(ControllerSettings(), k_posture=k_posture)
    loop = ClosedLoop(
        "perceptive", robot, PlantSettings(ideal=True), settings,
        InitialState(np.zeros(3), robot.home.copy()), 0.0, 0.01, 0,
    )  # fmt: skip
    J = robot.arm(robot.home).J_a
    null = np.linalg.svd(J)[2][-1]  # self-motion: the end-effector does not move (to first order)
    loop.plant.q[:] = robot.home + 0.05 * null  # in place: the plant integrates this array
    loop.meas = loop.plant.measure()
    T0 = robot.fk(np.zeros(3), loop.plant.q)
    for _ in range(200):  # two seconds of the operator holding still
        loop.step(np.zeros(6), False, False)
    offset = np.abs(loop.plant.q - robot.home).max()
    T = robot.fk(loop.plant.base, loop.plant.q)
    if k_posture == 0.0:
        assert offset > 0.9 * 0.05 * np.abs(null).max()  # nothing pulls it back
    else:
        assert offset < 1e-3 * 0.05  # e^(-k t) = e^(-10)
    assert np.abs(T[:3, 3] - T0[:3, 3]).max() < 2e-3  # the hand stays where it was


def _eq_16(plan, s_b, s_a, s_prev, dt, arm, meas, robot, st, world):
    """Eq. 16 in numpy, from the plan point and the desired pose at s*."""
    s_star = min(s_b, s_a)
    ref = plan.at(s_star)
    sigma = 0.0 if ref.sdot <= 0 else min(1.0, max(0.0, (s_star - s_prev) / (dt * ref.sdot)))
    ff_b = sigma if s_b > s_star + st.lead_tol_m else 1.0
    ff_a = sigma if s_a > s_star + st.lead_tol_m else 1.0
    p_ref, R_ref = plan.desired.pose_at(ref.k, ref.alpha)
    c, s = np.cos(meas.base[2]), np.sin(meas.base[2])
    T_world_base = np.array(
        [[c, -s, 0, meas.base[0]], [s, c, 0, meas.base[1]], [0, 0, 1, 0], [0, 0, 0, 1]]
    )
    T_wa = T_world_base @ robot.T_base_arm
    if world:
        p_a, R_a = T_wa[:3, :3].T @ (p_ref - T_wa[:3, 3]), T_wa[:3, :3].T @ R_ref
    else:
        p_a, R_a = ref.p_a, ref.R_a
    u = np.empty(robot.n_u)
    e_b = ref.r_b - np.array([meas.d_b, meas.base[2]])
    u[:2] = np.linalg.inv(robot.J_bu) @ (ff_b * ref.rdot_b + st.k_b * e_b)
    T_a = arm.T_arm_ee
    xdot = ff_a * ref.twist_a + st.k_a * np.concatenate(
        (p_a - T_a[:3, 3], pin.log3(R_a @ T_a[:3, :3].T))
    )
    u0 = ff_a * ref.u_a + st.k_posture * (ref.q_a - meas.q)  # the plan's posture, null space
    u[2:] = eq_11(arm.J_a, xdot, u0, st.damping)
    return u, T_wa @ T_a, p_ref, R_ref, s_star


@pytest.mark.parametrize("world", [False, True])
def test_perceptive_command_is_eq_16_in_numpy(robot, world):
    st = dataclasses.replace(ControllerSettings(), arm_reference="world" if world else "plan")
    rng = np.random.default_rng(4)
    start = Measurement(np.zeros(3), 0.0, robot.home.copy())
    ctrl = PerceptiveController(robot, st, start, 0.0)
    for _ in range(60):
        ctrl.plan.extend(np.array([0.05, 0.02, 0.0, 0.0, 0.0, 0.1]), 0.01)
    length = ctrl.plan.desired.length
    for _ in range(30):
        s_b, s_a = rng.uniform(0, length, size=2)
        meas = Measurement(
            0.01 * rng.normal(size=3),
            rng.uniform(0, 0.05),
            robot.home + 0.05 * rng.normal(size=robot.n_joints),
        )
        arm = robot.arm(meas.q)
        s_prev = min(s_b, s_a) - rng.uniform(0, 0.002)  # s* a step before: sigma in (0, 1)
        ctrl.command(meas, arm, s_prev, length, 0.01)
        out = ctrl.command(meas, arm, s_b, s_a, 0.01)
        expected = _eq_16(ctrl.plan, s_b, s_a, s_prev, 0.01, arm, meas, robot, st, world)
        got = (out.u, out.T_world_ee, out.p_ref, out.R_ref, out.s_star)
        for value, want in zip(got, expected, strict=True):
            assert np.allclose(value, want, atol=1e-9)
        assert (out.s_b, out.s_a) == (s_b, s_a)
