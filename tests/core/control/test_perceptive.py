"""The perceptive arm's null-space pull towards the plan's posture (beyond eq. 16)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coordtool.core.commands import InitialState
from coordtool.core.loop import ClosedLoop
from coordtool.core.settings import ControllerSettings, PlantSettings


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
