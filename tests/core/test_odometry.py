"""Wheel odometry against the closed-form arc and the plant's own base model."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.odometry import integrate_wheels


@pytest.mark.parametrize("eta", [1.0, 0.8])
def test_constant_wheel_speeds_drive_the_closed_form_arc(eta):
    r, W = 0.25, 0.6
    t = np.linspace(0.0, 4.0, 4001)
    wl, wr = 1.0, 1.6  # rad/s
    phi = np.column_stack([wl * t, wr * t])
    start = np.array([1.0, -2.0, 0.3])
    pose = integrate_wheels(phi, r, W, eta, start)
    v, w = r * (wl + wr) / 2, eta * r * (wr - wl) / W
    th = start[2] + w * t
    x = start[0] + v / w * (np.sin(th) - np.sin(start[2]))
    y = start[1] - v / w * (np.cos(th) - np.cos(start[2]))
    np.testing.assert_allclose(pose[:, 2], th, atol=1e-12)
    np.testing.assert_allclose(pose[:, 0], x, atol=1e-8)
    np.testing.assert_allclose(pose[:, 1], y, atol=1e-8)


def test_straight_and_turning_on_the_spot():
    phi = np.column_stack([np.arange(5.0), np.arange(5.0)])
    np.testing.assert_allclose(integrate_wheels(phi, 0.5, 1.0)[-1], [2.0, 0.0, 0.0])
    spin = np.column_stack([-np.arange(5.0), np.arange(5.0)])
    np.testing.assert_allclose(integrate_wheels(spin, 0.5, 1.0, 0.5)[-1], [0.0, 0.0, 2.0])
