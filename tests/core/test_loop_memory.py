"""The compiled loop releases the desired path behind the robot: what it holds stays bounded.

A long session must not keep a node per step. The traditional loop holds the nodes within
RELEASE_BEHIND of the contour tracker; the perceptive one also the path's poses and its
plan from the plan's segment (s_star, s_a, s_b) on, which a slower robot leaves behind the
operator: the nodes between the plan's segment and the newest are the path still to
follow, not a leak. The path's polyline, which only the tracker projects on, goes behind it,
whatever the controller keeps (the loop's rule: a plug-in's path too).
"""

from __future__ import annotations

import numpy as np

import coordtool.core.loop as core_loop
from coordtool.core.control import NamedController, TraditionalController
from coordtool.core.control.base import RELEASE_BEHIND
from coordtool.core.trace import ControllerTrace
from coordtool.scenarios import build_inputs, load_scenario

BLOCK = 1024  # rows the sink is handed at a time: the path is looked at every BLOCK steps
SLACK = RELEASE_BEHIND + 2 * BLOCK  # released every 64 steps, in blocks of 1024 nodes


class _Held:
    """A sink that notes, at each block, the nodes the loop's desired path holds."""

    def __init__(self, captured: dict[str, object]) -> None:
        self.captured = captured
        self.newest: list[int] = []
        self.held: list[int] = []
        self.behind_plan: list[int] = []
        self.plan_start: list[int] = []
        self.behind_tracker: list[int] = []

    def write(self, block: ControllerTrace) -> None:
        path = self.captured["controller"].desired  # type: ignore[attr-defined]
        line = path.polyline
        self.newest.append(len(path))
        self.held.append(line.capacity)
        k_plan = line.start + int(np.searchsorted(line.s, float(block.s_star[-1])))
        self.behind_plan.append(k_plan - line.start)
        s_ee = float(block.progress[-1]) * path.length  # the contour tracker's progress
        self.behind_tracker.append(int(np.searchsorted(line.s, s_ee)))
        plan = getattr(self.captured["controller"], "plan", None)
        if plan is not None:  # the plan's nodes are released from its segment on
            self.plan_start.append(plan.table.arm_line.start - line.start)


def _run(robot, monkeypatch, controller: str | NamedController, duration_s: float) -> _Held:
    captured: dict[str, object] = {}
    kernel_of = core_loop.loop_kernel

    def capture(robot, plant, ctrl, *args):  # type: ignore[no-untyped-def]
        captured["controller"] = ctrl
        return kernel_of(robot, plant, ctrl, *args)

    monkeypatch.setattr(core_loop, "loop_kernel", capture)
    sc = load_scenario("spaceball")
    inputs = build_inputs(sc, robot, duration_s=duration_s)
    sink = _Held(captured)
    core_loop.stream_controller(controller, robot, sc.plant, sc.controller, inputs, sink,
                                block_rows=BLOCK)  # fmt: skip
    return sink


def test_the_traditional_loop_holds_a_bounded_span_of_the_path(robot, monkeypatch):
    held = _run(robot, monkeypatch, "traditional", 240.0)
    assert held.newest[-1] > 6 * SLACK  # a node per step would be far more than the bound
    assert max(held.held) <= SLACK


def test_the_perceptive_loop_holds_nothing_behind_its_plan(robot, monkeypatch):
    held = _run(robot, monkeypatch, "perceptive", 240.0)
    assert held.newest[-1] > 6 * SLACK
    assert max(held.behind_plan) <= SLACK
    # the path's polyline, which only the tracker projects on, is released behind it
    assert max(held.behind_tracker) <= SLACK
    assert max(held.plan_start) <= 0  # the plan is released no further than the polyline


class _KeepsItsPath(TraditionalController):
    """A plug-in that keeps every node of its path (stepped in Python, ClosedLoop.step)."""

    def release_before(self, k: int) -> None:
        pass


def test_the_loop_releases_its_trackers_polyline_whatever_the_controller_keeps(robot, monkeypatch):
    held = _run(robot, monkeypatch, NamedController("keeps", _KeepsItsPath), 240.0)
    path = held.captured["controller"].desired  # type: ignore[attr-defined]
    assert len(path) > 6 * SLACK
    assert path.pose_at(0, 0.0)[0].shape == (3,)  # the controller's poses, all kept
    assert max(held.behind_tracker) <= SLACK and max(held.held) <= SLACK
