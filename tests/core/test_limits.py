"""Joint limits in the controllers and the weighted pseudo-inverse, against independent math."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.control.traditional import task_space_command
from coordtool.core.limits import LIMIT_BUFFER, LimitGuard, pinv_scale
from coordtool.core.metrics import limit_time_s, manipulability_min
from coordtool.core.settings import ControllerSettings
from tests.support.kinematics import whole_body


def _cost(q, lo, hi, zone):
    """H(q) = 1/2 sum of squared depths into the end zones of each range."""
    span = hi - lo
    below = np.minimum(q - (lo + zone * span), 0.0)
    above = np.maximum(q - (hi - zone * span), 0.0)
    return 0.5 * float(np.sum(below**2 + above**2))


def test_push_is_minus_the_gradient_of_the_zone_cost():
    lo, hi = np.array([-1.0, 0.0, -np.inf]), np.array([1.0, 0.35, np.inf])
    guard = LimitGuard(lo, hi, zone=0.1, gain=3.0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = np.array([rng.uniform(-1, 1), rng.uniform(0, 0.35), rng.uniform(-9, 9)])
        fd = [
            (_cost(q[:2] + e, lo[:2], hi[:2], 0.1) - _cost(q[:2] - e, lo[:2], hi[:2], 0.1)) / 2e-7
            for e in np.eye(2) * 1e-7
        ]
        np.testing.assert_allclose(guard.push(q)[:2], -3.0 * np.array(fd), atol=1e-6)
        assert guard.push(q)[2] == 0.0  # an unbounded joint has no limit to avoid
    assert np.all(guard.push(np.array([0.0, 0.175, 0.0])) == 0.0)  # mid-range: no push


def test_damper_never_lets_a_joint_reach_its_limit():
    lo, hi = np.array([-1.0, -2.0]), np.array([1.0, 2.0])
    guard = LimitGuard(lo, hi, zone=0.1, gain=1e-9)
    q, dt = np.array([0.5, -1.5]), 0.001
    for _ in range(5000):  # 5 s pushed at 3 rad/s towards the upper / lower limit
        q = q + dt * guard.damp(np.array([3.0, -3.0]), q)
    buffer = LIMIT_BUFFER * (hi - lo)
    assert q[0] < hi[0] - buffer[0] + 1e-9 and q[1] > lo[1] + buffer[1] - 1e-9
    assert q[0] > hi[0] - buffer[0] - 1e-3  # it got there, slowing down
    # moving away from a limit is never slowed
    u = np.array([-3.0, 3.0])
    assert np.array_equal(guard.damp(u, q), u)


def test_gain_zero_is_off():
    guard = LimitGuard(np.array([-1.0]), np.array([1.0]), zone=0.1, gain=0.0)
    u = np.array([5.0])
    assert guard.damp(u, np.array([0.999])) is u
    assert guard.push(np.array([0.999]))[0] == 0.0


def test_weighted_pseudo_inverse_is_the_numpy_formula(robot):
    rng = np.random.default_rng(2)
    guard = LimitGuard(robot.q_min, robot.q_max, 0.1, 0.0)
    for w_wheels, w_joints in ((1.0, 1.0), (0.2, 5.0), (30.0, 0.5)):
        settings = replace(ControllerSettings(), k_null=0.0, w_wheels=w_wheels, w_joints=w_joints)
        scale = pinv_scale(w_wheels, w_joints, robot.n_joints)
        base = np.array([0.3, -0.2, 0.4])
        q = robot.home + rng.uniform(-0.2, 0.2, robot.n_joints)
        T, J = whole_body(robot, base, q)
        p_d = T[:3, 3] + rng.uniform(-0.05, 0.05, 3)
        R_d = pin.exp3(rng.uniform(-0.1, 0.1, 3)) @ T[:3, :3]
        twist = rng.normal(size=6) * 0.1
        u, _ = task_space_command(
            robot, settings, base, q, robot.arm(q), p_d, R_d, twist, guard, scale
        )
        xdot = twist + settings.k_r * np.concatenate([p_d - T[:3, 3], pin.log3(R_d @ T[:3, :3].T)])
        W_inv = np.diag(scale**2)
        lam2 = settings.damping**2
        expected = W_inv @ J.T @ np.linalg.solve(J @ W_inv @ J.T + lam2 * np.eye(6), xdot)
        np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-12)


def test_heavier_joints_move_the_base_more(robot):
    guard = LimitGuard(robot.q_min, robot.q_max, 0.1, 0.0)
    base, q = np.zeros(3), robot.home
    T = robot.fk(base, q)
    twist = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])
    wheel = []
    for w_joints in (1.0, 10.0):
        settings = replace(ControllerSettings(), w_joints=w_joints)
        scale = pinv_scale(1.0, w_joints, robot.n_joints)
        u, _ = task_space_command(
            robot,
            settings,
            base,
            q,
            robot.arm(q),
            T[:3, 3].copy(),
            T[:3, :3].copy(),
            twist,
            guard,
            scale,
        )
        wheel.append(np.linalg.norm(u[:2]))
    assert wheel[1] > 2 * wheel[0]


def test_limit_time_and_manipulability_min(robot):
    t = np.arange(5) * 0.1
    q = np.tile(robot.home, (5, 1))
    span = robot.q_max[1] - robot.q_min[1]
    q[2, 1] = robot.q_max[1] - 0.005 * span  # within 1 % of the upper limit
    q[3, 1] = robot.q_min[1] + 0.009 * span  # within 1 % of the lower one
    assert limit_time_s(robot, t, q) == pytest.approx(0.2)
    w = [np.sqrt(np.linalg.det(J @ J.T)) for J in (robot.arm(qk).J_a for qk in q)]
    assert manipulability_min(robot, q) == pytest.approx(min(w), rel=1e-12)
