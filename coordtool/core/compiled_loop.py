"""The closed loop of a built-in controller stepped in compiled code (kernels/loop.pyx).

core.loop runs a ClosedLoop through here when its controller is the traditional or the
perceptive one (exactly those classes) and the robot's arm has a compiled model: the
kernel steps controller, tracker, recorder and plant over blocks of instants with no
Python call per step, and gives the rows ClosedLoop.step gives, to the last bit
(tests/core/test_compiled_loop.py). Plug-in controllers, the compensated one, arms
without a compiled model and the live loop keep ClosedLoop.step, the reference.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from coordtool.core.contour import PathTracker
from coordtool.core.control.perceptive import PerceptiveController
from coordtool.core.control.traditional import TraditionalController
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.plant import Plant
from coordtool.core.state import Measurement
from coordtool.core.trace import TraceRecorder
from coordtool.kernels.loop import PERCEPTIVE_LAW, TRADITIONAL_LAW, LoopKernel

__all__ = ["COMPILED_CONTROLLERS", "LoopKernel", "loop_kernel", "run_kernel"]

_LAWS = {TraditionalController: TRADITIONAL_LAW, PerceptiveController: PERCEPTIVE_LAW}
COMPILED_CONTROLLERS = frozenset((TraditionalController.name, PerceptiveController.name))
"""The built-in controllers' names whose steps run compiled (on an arm with a compiled model)."""


def loop_kernel(
    robot: MobileManipulator,
    plant: Plant,
    controller: object,
    tracker: PathTracker,
    meas: Measurement,
    t0_s: float,
    dt_s: float,
    rules: tuple[float, float, int, int],
) -> LoopKernel | None:
    """The compiled loop of a ClosedLoop that has taken no step yet, or None.

    None when the controller is not exactly a built-in the kernel has (a subclass may
    change any step) or the arm has no compiled model.

    Args:
        meas: the loop's first measurement.
        rules: (COMPLETE_FRACTION, REST_SPEED_MPS, the steps between releases of path
            nodes, RELEASE_BEHIND): core.loop's.
    """
    law = _LAWS.get(type(controller))
    arm = robot.compiled
    if law is None or arm is None:
        return None
    assert isinstance(controller, TraditionalController | PerceptiveController)
    s = controller.settings
    # the controller's own guard, weights and reference, so that both loops run the same
    if isinstance(controller, PerceptiveController):
        plan = controller.plan
        guard, scale, world, table = plan.guard, plan.scale, controller.world_reference, plan.table
    else:
        guard, scale, world, table = controller.guard, controller.scale, False, None
    perceptive = (s.k_b, s.k_a, s.k_posture, s.lead_tol_m, world, robot.J_bu_inv)
    limits = (guard.active, guard.gain, guard.damper_rate, *guard.bounds)
    base_lag, arm_lag, noise = plant.kernel_state()
    return LoopKernel(
        law, arm, robot.T_base_arm, robot.half_r, robot.r_over_w, t0_s, dt_s,
        (s.k_r, s.k_null, s.damping), perceptive, limits,
        scale, base_lag, arm_lag, plant.base, plant.wheel, plant.q, plant.qd, plant.d_b,
        noise, controller.desired, tracker, table,
        np.ascontiguousarray(meas.base, float), float(meas.d_b),
        np.ascontiguousarray(meas.q, float), rules,
    )  # fmt: skip


def run_kernel(
    kernel: LoopKernel,
    plant: Plant,
    rec: TraceRecorder,
    blocks: Iterable[tuple[int, np.ndarray, np.ndarray]],
    n_cmd: int,
    on_step: Callable[[int], None] | None,
) -> int | None:
    """Step the kernel over the blocks of instants until it is done or they end.

    Args:
        blocks: (first step, twists (N, 6), blocked (N, 2) bool: base, arm) in order.
        n_cmd: the steps of the session (the run may be done only after them).
        on_step: told the steps taken after each stretch of them.

    Returns:
        The step at which the run was done, or None. The plant's state, the recorder's
        rows and the kernel's measurement are those after the last step taken.
    """
    for _, twists, blocked in blocks:
        flags = np.ascontiguousarray(blocked, dtype=np.uint8)
        i, size = 0, twists.shape[0]
        while i < size:
            m = min(rec.free_rows(), size - i)
            taken = kernel.run(
                twists[i : i + m], flags[i : i + m], plant.draws(m), n_cmd,
                rec.f, rec.u, rec.base, rec.q, rec.blocked.view(np.uint8), rec.progress, rec.n,
            )  # fmt: skip
            rec.n += taken
            plant.d_b = kernel.d_b
            i += taken
            if on_step is not None:
                on_step(taken)
            if kernel.done:
                return kernel.k - 1
    return None
