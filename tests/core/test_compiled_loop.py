"""The compiled closed loop (core.compiled_loop) gives ClosedLoop.step's rows, to the last bit.

Every case runs a controller twice on the same inputs, compiled and in Python
(compiled=False: ClosedLoop.step, the reference), and compares every array of the traces
(NaN where NaN) with a tolerance of zero, the tail and the number of steps included.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.compiled_loop import COMPILED_CONTROLLERS, LoopKernel
from coordtool.core.control import NamedController, TraditionalController
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import ClosedLoop, run_controller, stream_controller
from coordtool.core.trace import ROW_FIELDS, ControllerTrace
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot
from tests.support.vendor import KINOVA_TOML, write_robot

NOISY = {"base_noise_m": 0.002, "base_noise_rad": 0.003, "joint_noise_rad": 0.001}
BLOCKS = (BlockEvent(BlockTarget.BASE, 3.0, 4.5), BlockEvent(BlockTarget.ARM, 6.0, 7.25))
ARRAYS = (*(name for name, _ in ROW_FIELDS), "u", "base", "q", "blocked_base",
          "blocked_arm", "progress")  # fmt: skip
COMPILED = ("traditional", "perceptive")


def _same(a: ControllerTrace, b: ControllerTrace) -> None:
    assert (a.controller, a.steps, a.tail_s) == (b.controller, b.steps, b.tail_s)
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert np.array_equal(x, y, equal_nan=True), name


def _inputs(robot, scenario: str, **changes):
    sc = load_scenario(scenario)
    return sc, build_inputs(sc, robot, **changes)


# (scenario, seed, duration, plant changes, events): the shipped scenarios with their own
# obstacle (straight-line) or added ones, noisy, ideal and default plants, several seeds
CASES = [
    ("spaceball", 0, 12.0, {}, None),
    ("spaceball", 3, 12.0, NOISY, BLOCKS),
    ("spaceball", 2, 8.0, {"ideal": True}, None),
    ("spaceball", 5, 8.0, {"slip_v_std": 0.0, "slip_omega_std": 0.0}, BLOCKS),
    ("straight-line", 0, None, {}, None),
    ("straight-line", 1, None, NOISY, None),
    ("straight-line", 0, None, {"ideal": True}, None),
]


@pytest.mark.parametrize("controller", COMPILED)
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}-{'_'.join(c[3]) or 'plant'}")
def test_compiled_rows_equal_python_rows(robot, case, controller):
    scenario, seed, duration, changes, events = case
    extra = {} if duration is None else {"duration_s": duration}
    if events is not None:
        extra["events"] = events
    sc, inputs = _inputs(robot, scenario, seed=seed, **extra)
    plant = replace(sc.plant, **changes)
    a = run_controller(controller, robot, plant, sc.controller, inputs)
    b = run_controller(controller, robot, plant, sc.controller, inputs, compiled=False)
    _same(a, b)
    assert a.tail_s is not None  # the done step was reached: the tail's rule is compared


@pytest.mark.parametrize("controller", COMPILED)
def test_a_run_that_never_rests_ends_with_its_tail(robot, controller):
    """tail_max_s too short to settle: both loops stop at max_steps, tail None."""
    sc, inputs = _inputs(robot, "spaceball", seed=1, duration_s=6.0)
    inputs = replace(inputs, tail_max_s=0.05)
    a = run_controller(controller, robot, sc.plant, sc.controller, inputs)
    b = run_controller(controller, robot, sc.plant, sc.controller, inputs, compiled=False)
    _same(a, b)
    assert a.tail_s is None


class _Blocks:
    def __init__(self) -> None:
        self.blocks: list[ControllerTrace] = []

    def write(self, block: ControllerTrace) -> None:
        self.blocks.append(ControllerTrace(**{
            f: (getattr(block, f).copy() if isinstance(getattr(block, f), np.ndarray)
                else getattr(block, f))
            for f in ControllerTrace.__dataclass_fields__
        }))  # fmt: skip


@pytest.mark.parametrize("controller", COMPILED)
@pytest.mark.parametrize("rows", [97, 1000])
def test_block_boundaries_that_do_not_divide_the_run(robot, monkeypatch, controller, rows):
    """Streamed in blocks of `rows` (the recorder's), the instants taken 333 at a time
    (the loop's): neither divides the run, and the rows are those of the whole run."""
    monkeypatch.setattr("coordtool.core.loop.BLOCK_ROWS", 333)
    sc, inputs = _inputs(robot, "spaceball", seed=4, duration_s=10.0, events=BLOCKS)
    plant = replace(sc.plant, **NOISY)
    whole = run_controller(controller, robot, plant, sc.controller, inputs, compiled=False)
    assert whole.steps % rows and whole.steps % 333
    sinks = {True: _Blocks(), False: _Blocks()}
    args = (controller, robot, plant, sc.controller, inputs)
    runs = {
        compiled: stream_controller(*args, sink, block_rows=rows, compiled=compiled)
        for compiled, sink in sinks.items()
    }
    assert runs[True] == runs[False]
    assert runs[True].steps == whole.steps and runs[True].tail_s == whole.tail_s
    for compiled, sink in sinks.items():
        assert [b.steps for b in sink.blocks[:-1]] == [rows] * (len(sink.blocks) - 1)
        for name in ARRAYS:
            joined = np.concatenate([getattr(b, name) for b in sink.blocks])
            assert np.array_equal(joined, getattr(whole, name), equal_nan=True), (compiled, name)


def test_steps_are_reported_as_taken(robot):
    sc, inputs = _inputs(robot, "straight-line")
    counts: list[int] = []
    trace = run_controller("perceptive", robot, sc.plant, sc.controller, inputs, counts.append)
    assert sum(counts) == trace.steps


def _loop(robot, controller, sc, inputs) -> ClosedLoop:
    return ClosedLoop(controller, robot, sc.plant, sc.controller, inputs.initial,
                      inputs.window_s[0], inputs.dt_s, inputs.seed)  # fmt: skip


class _OwnTraditional(TraditionalController):
    """A plug-in that changes nothing: still a plug-in, stepped in Python."""


def test_only_the_built_ins_on_a_compiled_arm_run_compiled(robot):
    sc, inputs = _inputs(robot, "straight-line")
    assert set(COMPILED) == COMPILED_CONTROLLERS
    for name in COMPILED:
        assert isinstance(_loop(robot, name, sc, inputs).kernel(), LoopKernel)
    assert _loop(robot, "compensated", sc, inputs).kernel() is None
    plug_in = NamedController("own", _OwnTraditional)
    assert _loop(robot, plug_in, sc, inputs).kernel() is None
    python_arm = MobileManipulator(robot.config, robot.model, robot.urdf_text, compiled=False)
    assert _loop(python_arm, "traditional", sc, inputs).kernel() is None
    stepped = _loop(robot, "traditional", sc, inputs)
    stepped.step(np.zeros(6), False, False)
    assert stepped.kernel() is None  # from its first step only


def test_the_loop_is_left_as_the_python_loop_leaves_it(robot):
    sc, inputs = _inputs(robot, "spaceball", seed=2, duration_s=5.0)
    plant = replace(sc.plant, **NOISY)
    loops = []
    for compiled in (True, False):
        loop = ClosedLoop("perceptive", robot, plant, sc.controller, inputs.initial,
                          inputs.window_s[0], inputs.dt_s, inputs.seed)  # fmt: skip
        kernel = loop.kernel() if compiled else None
        n = 300
        if kernel is None:
            for _ in range(n):
                loop.step(np.full(6, 0.01), False, False)
        else:
            assert kernel.run(np.full((n, 6), 0.01), np.zeros((n, 2), np.uint8),
                              loop.plant.draws(n), n, loop._rec.f, loop._rec.u, loop._rec.base,
                              loop._rec.q, loop._rec.blocked.view(np.uint8), loop._rec.progress,
                              0) == n  # fmt: skip
            loop._rec.n = n
            loop.plant.d_b = kernel.d_b
            loop.synced(kernel)
        loops.append(loop)
    a, b = loops
    assert (a.k, a.progress, a.plant.d_b) == (b.k, b.progress, b.plant.d_b)
    assert a.speed_mps == b.speed_mps
    for x, y in zip(a.meas, b.meas, strict=True):
        assert np.array_equal(x, y)
    for name in ("base", "wheel", "q", "qd"):
        assert np.array_equal(getattr(a.plant, name), getattr(b.plant, name)), name
    _same(a.trace(), b.trace())


def test_loop_kernel_refuses_wrong_arrays(robot):
    sc, inputs = _inputs(robot, "straight-line")
    kernel = _loop(robot, "traditional", sc, inputs).kernel()
    assert kernel is not None
    n = robot.n_joints
    good = {"twists": np.zeros((4, 6)), "blocked": np.zeros((4, 2), np.uint8),
            "noise": np.zeros(4 * kernel.draws_per_step), "n_cmd": 4,
            "f": np.zeros((8, 22)), "u": np.zeros((8, n + 2)), "base": np.zeros((8, 3)),
            "q": np.zeros((8, n)), "blocked_out": np.zeros((8, 2), np.uint8),
            "progress": np.zeros(8), "row0": 0}  # fmt: skip
    for change, message in (
        ({"twists": np.zeros((4, 5))}, "twists has shape (4, 5); expected (4, 6)"),
        ({"blocked": np.zeros((3, 2), np.uint8)}, "blocked has shape (3, 2); expected (4, 2)"),
        ({"row0": 5}, "rows from 5 of 8 for 4 steps"),
        ({"u": np.zeros((8, n))}, f"u has shape (8, {n}); expected (8, {n + 2})"),
        ({"progress": np.zeros(7)}, "progress has 7 values; expected 8"),
    ):
        with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
            kernel.run(**(good | change))
    assert kernel.run(**good) == 4


@pytest.mark.parametrize("controller", COMPILED)
def test_an_arm_with_continuous_joints_runs_compiled_with_the_same_rows(controller, tmp_path):
    """Kinova j2s6s200: six joints, three continuous (no limit: the guard's infinite zones)."""
    robot = load_robot(write_robot(tmp_path, KINOVA_TOML))
    assert robot.joints.kinds.count("continuous") == 3 and robot.compiled is not None
    sc, inputs = _inputs(robot, "spaceball", seed=6, duration_s=4.0)
    plant = replace(sc.plant, **NOISY)
    assert isinstance(_loop(robot, controller, sc, inputs).kernel(), LoopKernel)
    a = run_controller(controller, robot, plant, sc.controller, inputs)
    b = run_controller(controller, robot, plant, sc.controller, inputs, compiled=False)
    _same(a, b)
