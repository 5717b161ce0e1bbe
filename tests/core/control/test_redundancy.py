"""Eq. 11: the compiled damped solve and null-space motion against numpy and invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from coordtool.core.control.redundancy import resolve
from tests.core.control.laws import eq_11

finite = st.floats(-3, 3, allow_nan=False)


def damped_pinv(J, damping):
    """J^+ of the compiled solve, column by column: J^+ e_i is resolve(J, e_i, 0)."""
    return np.column_stack([resolve(J, e, np.zeros(J.shape[1]), damping) for e in np.eye(6)])


@settings(max_examples=60, deadline=None)
@given(
    arrays(float, (6, 9), elements=finite),
    arrays(float, 6, elements=finite),
    arrays(float, 9, elements=finite),
)
def test_resolve_is_eq_11_with_moore_penrose(J, xdot, u0):
    # the solve goes through J J^T, whose condition is cond(J)^2: its relative error is
    # about cond(J)^2 eps, 1e-10 at the bound (1e6 let a 1.6e4 answer be 1e-6 off)
    if np.linalg.matrix_rank(J) < 6 or np.linalg.cond(J) > 1e3:
        return
    pinv = np.linalg.pinv(J)
    expected = pinv @ xdot + (np.eye(9) - pinv @ J) @ u0
    scale = 1.0 + np.abs(expected).max()
    assert np.allclose(resolve(J, xdot, u0, 0.0), expected, rtol=0, atol=1e-8 * scale)
    assert np.allclose(damped_pinv(J, 0.0), pinv, rtol=0, atol=1e-8 * (1.0 + np.abs(pinv).max()))


def test_null_space_motion_does_not_move_the_task():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 9))
    xdot = rng.normal(size=6)
    u_a = resolve(J, xdot, np.zeros(9), 0.0)
    u_b = resolve(J, xdot, rng.normal(size=9) * 10, 0.0)
    assert np.allclose(J @ u_a, xdot) and np.allclose(J @ u_b, xdot)
    # without u0 the solution is the minimum-norm one
    assert np.linalg.norm(u_a) <= np.linalg.norm(u_b)


def test_damping_bounds_the_velocity_near_a_singularity():
    J = np.zeros((6, 9))
    J[:5, :5] = np.eye(5)
    J[5, 5] = 1e-9  # nearly singular row
    u = resolve(J, np.ones(6), np.zeros(9), 0.05)
    assert np.abs(u).max() < 30.0
    assert np.allclose(damped_pinv(J, 0.05), J.T @ np.linalg.inv(J @ J.T + 0.0025 * np.eye(6)))


@pytest.mark.parametrize("damping", [0.0, 1e-3, 0.05])
@pytest.mark.parametrize("rank", [6, 5, 3])
def test_resolve_matches_the_pseudo_inverse_also_at_a_singularity(damping, rank):
    rng = np.random.default_rng(rank)
    for _ in range(20):
        J = rng.normal(size=(6, rank)) @ rng.normal(size=(rank, 9))
        xdot, u0 = rng.normal(size=6), rng.normal(size=9)
        assert np.allclose(resolve(J, xdot, u0, damping), eq_11(J, xdot, u0, damping), atol=1e-8)
