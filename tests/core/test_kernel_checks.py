"""Every wrapper of the compiled kernels refuses a wrong array: a ValueError, never an abort."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable

import numpy as np
import pytest

from coordtool.core import hand
from coordtool.core.commands import InitialState
from coordtool.core.contour import PathTracker
from coordtool.core.control.perceptive import PerceptiveController
from coordtool.core.control.plan import MotionPlan
from coordtool.core.control.polyline import Polyline, RowTable
from coordtool.core.control.redundancy import resolve
from coordtool.core.control.reference import DesiredPath
from coordtool.core.control.traditional import TraditionalController, task_space_command
from coordtool.core.hand import HandTwists
from coordtool.core.loop import ClosedLoop
from coordtool.core.plant import Plant
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.core.state import Measurement
from coordtool.core.trace import TraceRecorder
from tests.support.kinematics import guard_and_scale

SETTINGS = ControllerSettings()
TWIST = np.array([0.05, 0.02, 0.0, 0.0, 0.0, 0.1])


def _start(robot) -> Measurement:
    return Measurement(base=np.zeros(3), d_b=0.0, q=robot.home.copy())


def _hand() -> hand.Hand:
    """The kernel behind core.hand.HandTwists, which sizes its runs itself."""
    return hand.Hand(np.array([0]), np.ones((1, 6)), 4, 0.5, 0.01, np.ones(3), 0.0)


def _plan(robot) -> MotionPlan:
    plan = MotionPlan(robot, SETTINGS, _start(robot), 0.0)
    for _ in range(5):
        plan.extend(TWIST, 0.01)
    return plan


def _path() -> DesiredPath:
    path = DesiredPath(np.eye(4), 0.0, 0.3)
    for _ in range(5):
        path.advance(TWIST, 0.01)
    return path


def _line(width: int = 2, nodes: int = 5) -> Polyline:
    line = Polyline(width, 5, 20)
    for i in range(nodes):
        line.append(float(i), np.full(width, float(i)))
    return line


def _command(robot, **changes):
    arm = robot.arm(robot.home)
    args = {"base": np.zeros(3), "q": robot.home, "arm": arm, "p_d": np.zeros(3),
            "R_d": np.eye(3), "twist_d": TWIST} | changes  # fmt: skip
    return task_space_command(
        robot,
        SETTINGS,
        **args,
        **dict(zip(("guard", "scale"), guard_and_scale(robot, SETTINGS), strict=True)),
    )


def _perceptive(robot, meas: Measurement | None = None, arm=None):
    ctrl = PerceptiveController(robot, SETTINGS, _start(robot), 0.0)
    ctrl.step(TWIST, _start(robot), 0.01)
    meas = _start(robot) if meas is None else meas
    return ctrl.command(meas, robot.arm(robot.home) if arm is None else arm, 0.0, 0.0, 0.01)


# (what is called, the message it must give); each builds its own objects
CASES: dict[str, tuple[Callable[..., object], str]] = {
    "arm q": (lambda r: r.arm(r.home[:5]), r"q \(7,\)"),
    "fk base": (lambda r: r.fk(np.zeros(2), r.home), "base has 2 values; expected 3"),
    "manipulability_gradient J_a": (
        lambda r: r.manipulability_gradient(np.ones((5, 7))),
        r"J_a has shape \(5, 7\)",
    ),
    "manipulability_gradient too many joints": (
        lambda r: r.manipulability_gradient(np.ones((6, 40))),
        "1 <= n <= 34",
    ),
    "resolve u0": (
        lambda r: resolve(np.ones((6, 9)), np.zeros(6), np.zeros(3), 0.0),
        "u0 has 3 values",
    ),
    "resolve xdot": (
        lambda r: resolve(np.ones((6, 9)), np.zeros(3), np.zeros(9), 0.0),
        "xdot has 3 values",
    ),
    "resolve J": (
        lambda r: resolve(np.ones((3, 9)), np.zeros(6), np.zeros(9), 0.0),
        r"J has shape \(3, 9\)",
    ),
    "resolve J of one dimension": (
        lambda r: resolve(np.ones(9), np.zeros(6), np.zeros(9), 0.0),
        "wrong number of dimensions",
    ),
    "task_space_command twist": (
        lambda r: _command(r, twist_d=np.zeros(3)),
        "twist has 3 values; expected 6",
    ),
    "task_space_command base": (lambda r: _command(r, base=np.zeros(4)), "base has 4 values"),
    "task_space_command R_d": (lambda r: _command(r, R_d=np.eye(4)), r"R_d has shape \(4, 4\)"),
    "task_space_command p_d": (lambda r: _command(r, p_d=np.zeros(2)), "p_d has 2 values"),
    "traditional step twist": (
        lambda r: TraditionalController(r, SETTINGS, _start(r), 0.0).step(
            np.zeros(5), _start(r), 0.01
        ),
        "twist has 5 values",
    ),
    "traditional step base": (
        lambda r: TraditionalController(r, SETTINGS, _start(r), 0.0).step(
            TWIST, Measurement(np.zeros(2), 0.0, r.home.copy()), 0.01
        ),
        "base has 2 values",
    ),
    "perceptive command q": (
        lambda r: _perceptive(r, Measurement(np.zeros(3), 0.0, r.home[:6].copy()), r.arm(r.home)),
        "q has 6 values; expected 7",
    ),
    "perceptive command base": (
        lambda r: _perceptive(r, Measurement(np.zeros(2), 0.0, r.home.copy())),
        "base has 2 values",
    ),
    "perceptive command J_a": (
        lambda r: _perceptive(r, arm=r.arm(r.home)._replace(J_a=np.ones((6, 6)))),
        r"J_a has shape \(6, 6\); expected \(6, 7\)",
    ),
    "perceptive step twist": (
        lambda r: PerceptiveController(r, SETTINGS, _start(r), 0.0).step(
            np.zeros(7), _start(r), 0.01
        ),
        "twist has 7 values",
    ),
    "plan extend twist": (lambda r: _plan(r).extend(np.zeros(3), 0.01), "twist has 3 values"),
    "plan project_arm": (lambda r: _plan(r).project_arm(np.eye(3), 0), r"T_arm_ee has shape"),
    "plan project_base window": (
        lambda r: _plan(r).project_base(_start(r), 10_000),
        "k_prev = 10000",
    ),
    "desired path pose": (lambda r: DesiredPath(np.eye(3), 0.0, 0.3), r"T_world_ee has shape"),
    "desired path advance": (lambda r: _path().advance(np.zeros(3), 0.01), "twist has 3"),
    "desired path pose_at": (lambda r: _path().pose_at(6, 0.0), "k = 6; expected 0 <= k < 6"),
    "desired path depart_time": (lambda r: _path().depart_time(-1, 0.0), "k = -1"),
    "desired path distance_to": (lambda r: _path().distance_to(0, 0.0, np.zeros(2)), "p has 2"),
    "desired path released node": (lambda r: _released_path().pose_at(5, 0.0), "2048 <= k"),
    "path tracker p": (
        lambda r: PathTracker(_path()).update(np.zeros(2), np.eye(3), 0.0),
        "p has 2 values",
    ),
    "path tracker R": (
        lambda r: PathTracker(_path()).update(np.zeros(3), np.eye(4), 0.0),
        r"R has shape \(4, 4\)",
    ),
    "path tracker released segment": (
        lambda r: PathTracker(_released_path()).update(np.zeros(3), np.eye(3), 0.0),
        "k_front = 0; expected 2048 <= k_front",
    ),
    "hand targets": (
        lambda r: HandTwists(np.array([0, 2]), np.ones((2, 5)), 4, 0.5, 0.01, (1, 1, 1), 0),
        r"targets has shape \(2, 5\); expected \(2, 6\)",
    ),
    "hand bands": (
        lambda r: HandTwists(np.array([0]), np.ones((1, 6)), 4, 0.5, 0.01, (1, 1), 0),
        "bands has 2 values",
    ),
    "hand starts": (
        lambda r: HandTwists(np.array([0, 7]), np.ones((2, 6)), 4, 0.5, 0.01, (1, 1, 1), 0),
        r"starts\[1\] = 7",
    ),
    "hand run past its samples": (
        lambda r: _hand().run(np.empty((5, 6))),
        "5 samples from 0; expected at most 4",
    ),
    "hand run rows": (
        lambda r: _hand().run(np.empty((2, 5))),
        "out's rows has 5 values",
    ),
    "desired path advance_rows p": (
        lambda r: _path().advance_rows(
            np.zeros((4, 6)), 0.01, np.empty((3, 3)), np.empty((4, 3, 3)), 0, 4096, 2
        ),
        r"p has shape \(3, 3\); expected \(4, 3\)",
    ),
    "desired path advance_rows twists": (
        lambda r: _path().advance_rows(
            np.zeros((4, 5)), 0.01, np.empty((4, 3)), np.empty((4, 3, 3)), 0, 4096, 2
        ),
        r"twists has shape \(4, 5\); expected \(4, 6\)",
    ),
    "desired path advance_rows R": (
        lambda r: _path().advance_rows(
            np.zeros((4, 6)), 0.01, np.empty((4, 3)), np.empty((4, 3, 2)), 0, 4096, 2
        ),
        "R's rows has 2 values",
    ),
    "desired path advance_rows rule": (
        lambda r: _path().advance_rows(
            np.zeros((4, 6)), 0.01, np.empty((4, 3)), np.empty((4, 3, 3)), 0, 0, 2
        ),
        "release_every = 0",
    ),
    "polyline width": (lambda r: Polyline(0, 5, 5), "width 0"),
    "polyline append": (lambda r: _line().append(9.0, np.zeros(3)), "y has 3 values"),
    "polyline project y": (lambda r: _line().project(np.zeros(3), 0), "y has 3 values"),
    "polyline project empty": (lambda r: Polyline(2, 5, 5).project(np.zeros(2), 0), "no node"),
    "polyline project k_prev": (lambda r: _line().project(np.zeros(2), 4), "k_prev = 4"),
    "polyline project_pose width": (
        lambda r: _line().project_pose(np.zeros(3), np.eye(3), 1.0, 0.1, 0),
        "width 2",
    ),
    "polyline project_pose R": (
        lambda r: _line(12).project_pose(np.zeros(3), np.eye(4), 1.0, 0.1, 0),
        r"R has shape",
    ),
    "polyline node_dist2 k": (
        lambda r: _line(12).node_dist2(np.zeros(3), np.eye(3), 1.0, 0.1, 5),
        "k = 5",
    ),
    "polyline locate empty": (lambda r: Polyline(1, 5, 5).locate(0.0), "no node"),
    "polyline s_at": (lambda r: _line().s_at(7), "k = 7"),
    "row table width": (lambda r: RowTable(0), "width 0"),
    "row table append": (lambda r: RowTable(3).append(np.zeros(4)), "row has 4 values"),
    "row table row": (lambda r: RowTable(3).row(0), "kept rows"),
    "plant base": (
        lambda r: Plant(r, PlantSettings(), np.zeros(2), r.home, 0.01, 0),
        "base has 2 values",
    ),
    "plant q": (
        lambda r: Plant(r, PlantSettings(), np.zeros(3), r.home[:5], 0.01, 0),
        "q has 5 values",
    ),
    "plant step": (
        lambda r: Plant(r, PlantSettings(), np.zeros(3), r.home, 0.01, 0).step(
            np.zeros(7), False, False
        ),
        "u_cmd has 7 values",
    ),
    "closed loop twist": (
        lambda r: ClosedLoop(
            "traditional",
            r,
            PlantSettings(),
            SETTINGS,
            InitialState(np.zeros(3), r.home),
            0.0,
            0.01,
            0,
        ).step(np.zeros(4), False, False),
        "twist has 4 values",
    ),
    "trace recorder pose": (
        lambda r: TraceRecorder(4, 7).record_pose(
            0.0, np.eye(3), np.zeros(3), np.eye(3), 0.0, 0.0, 0.0
        ),
        r"T has shape \(3, 3\)",
    ),
}


def _released_path() -> DesiredPath:
    path = DesiredPath(np.eye(4), 0.0, 0.3)
    for _ in range(3000):
        path.advance(TWIST, 0.01)
    path.release_before(2500)
    return path


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_wrong_array_is_a_clear_error(robot, case):
    call, message = CASES[case]
    with pytest.raises((ValueError, IndexError), match=message):
        call(robot)


@pytest.mark.parametrize(
    "J_a", [np.ones((6, 7), dtype=np.float32), np.ones(7)], ids=["float32", "one dimension"]
)
def test_a_wrong_dtype_or_dimension_is_a_value_error(robot, J_a):
    with pytest.raises(ValueError, match="Buffer"):
        robot.manipulability_gradient(J_a)


def test_a_strided_view_is_read_as_it_is(robot):
    J = robot.arm(robot.home).J_a
    strided = np.asfortranarray(J)
    w, grad = robot.manipulability_gradient(J)
    assert robot.manipulability_gradient(strided)[0] == w
    assert np.array_equal(robot.manipulability_gradient(strided)[1], grad)


def test_the_reported_aborts_are_value_errors_in_the_kernels_themselves():
    """resolve_task with a (3,) u for a (6, 9) J aborted the interpreter (free(): invalid
    pointer); world_ee wrote silently into a 2x2 array. Run apart: an abort must not take
    the test session with it."""
    code = """
import numpy as np
from coordtool.kernels.control import resolve_task, world_ee
for call in (
    lambda: resolve_task(np.zeros(3), np.ones((6, 9)), np.zeros(6), np.zeros(9), 0.0),
    lambda: world_ee(np.zeros((2, 2)), np.zeros(3), np.eye(4), np.eye(4)),
):
    try:
        call()
    except ValueError as err:
        print(err)
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        "resolve_task: u has 3 values; expected 9",
        "world_ee: T_out has shape (2, 2); expected (4, 4)",
    ]
