"""The Robotics Toolbox comparison (issue 16): its resolved-rate loop on its 9-DOF Frankie.

Per step, the same shape of work as the traditional controller's (eq. 11-12): the
end-effector pose, the pose error to a moving goal, the whole robot's Jacobian, the
gradient of the manipulability and a damped least-squares solve with that gradient in the
null space. Everything robot-specific is the Robotics Toolbox's own public API
(``fkine``, ``p_servo``, ``jacob0``, ``jacobm``) on ``roboticstoolbox.models.ETS.Frankie``
(a Panda on a base that turns and drives: 9 joints); the loop around it is numpy.

Benchmark only: roboticstoolbox-python (the ``bench`` extra of pyproject.toml) lives in a
venv of its own, which ``make bench`` makes (``.venv-rtb``) and runs this file in (``python
rtb.py STEPS REPEATS`` prints the figure as JSON; the file imports numpy alone). In the
project's venv its packages would change the other figures: with them installed, a 600 s
simulate peaked at 221 MiB instead of 183 (imports that look for what is installed).
Without it the figure says why (the error line) and the bench keeps the floor ratio.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import numpy as np

__all__ = [
    "DISTRIBUTION",
    "TARGET",
    "RtbStep",
    "resolved_rate",
    "rtb_figures",
    "rtb_row",
    "rtb_step",
]

DISTRIBUTION = "roboticstoolbox-python"
TARGET = 8.0
"""Issue 16: each controller's step at least this many times faster than the toolbox's."""


class RateRobot(Protocol):
    """What the loop asks of a robot: the Robotics Toolbox's calls of these names."""

    n: int

    def fkine(self, q: np.ndarray) -> Any: ...
    def jacob0(self, q: np.ndarray) -> np.ndarray: ...
    def jacobm(self, *, J: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, slots=True)
class RtbStep:
    """The comparison's figure: seconds per step, or why there is none.

    Attributes:
        s_per_step: the best of the repeats [s], None when the toolbox is unavailable.
        steps: steps per repeat.
        final_error_m: the end-effector's distance to the goal after the last step (the
            loop tracks: under a mm behind a goal moving at 0.1 m/s).
        version: the toolbox's version; unavailable: "" or the import's error line.
    """

    s_per_step: float | None
    steps: int
    final_error_m: float
    version: str
    unavailable: str


def resolved_rate(
    robot: RateRobot,
    servo: Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, bool]],
    q0: np.ndarray,
    steps: int,
    dt: float = 0.01,
    gain: float = 2.0,
    k_null: float = 1.0,
    damping: float = 0.01,
) -> tuple[np.ndarray, float]:
    """Track a goal moving at 0.1 m/s along world x: qdot = J^+ v + (I - J^+ J) k_null dw/dq.

    v is the servo's end-effector twist (``p_servo``, angle-axis: the pose error times gain,
    world-aligned, as the traditional controller's) plus the goal's own velocity;
    J^+ = J^T (J J^T + damping^2 I)^-1 of the world-frame Jacobian J (jacob0) and dw/dq
    the manipulability's gradient (jacobm).

    Returns:
        (the final q, the end-effector's final distance to the goal [m]).
    """
    q = np.array(q0, dtype=float)
    T0 = np.asarray(robot.fkine(q).A)
    goal = T0.copy()
    v_goal = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    eye_n, eye_6 = np.eye(robot.n), damping**2 * np.eye(6)
    Te = T0
    for k in range(steps):
        goal[:3, 3] = T0[:3, 3] + v_goal[:3] * (k * dt)
        Te = np.asarray(robot.fkine(q).A)
        v, _ = servo(Te, goal, gain)
        twist = v + v_goal
        J = robot.jacob0(q)
        dw = np.ravel(robot.jacobm(J=J))
        J_pinv = J.T @ np.linalg.solve(J @ J.T + eye_6, np.eye(6))
        qd = J_pinv @ twist + (eye_n - J_pinv @ J) @ (k_null * dw)
        q += qd * dt
    goal[:3, 3] = T0[:3, 3] + v_goal[:3] * ((steps - 1) * dt)
    return q, float(np.linalg.norm(Te[:3, 3] - goal[:3, 3]))


def rtb_step(steps: int = 3000, repeats: int = 3, python: str | None = None) -> RtbStep:
    """The Robotics Toolbox loop's seconds per step on Frankie (best of ``repeats``).

    Args:
        python: the interpreter of a venv holding the toolbox (make bench's
            .venv-rtb/bin/python): the loop runs there, as its own process; None: here.

    Without the toolbox (or with one that cannot load Frankie): s_per_step None and the
    error line, e.g. "No module named 'roboticstoolbox'".
    """
    if python is None:
        return _measure(steps, repeats)
    try:
        proc = subprocess.run(
            [python, __file__, str(steps), str(repeats)],
            capture_output=True,
            text=True,
            timeout=900,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as err:
        return RtbStep(None, steps, math.nan, "", f"{type(err).__name__}: {python}: {err}")
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        return RtbStep(None, steps, math.nan, "", f"{python}: {last}")
    return RtbStep(**json.loads(proc.stdout))


def _measure(steps: int, repeats: int) -> RtbStep:
    try:
        import roboticstoolbox as rtb

        robot = rtb.models.ETS.Frankie()
        q0 = np.asarray(robot.qr, dtype=float)
        servo = rtb.p_servo
        version = str(getattr(rtb, "__version__", "?"))
    except Exception as err:  # ImportError, or a toolbox that cannot build its robot
        line = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        return RtbStep(None, steps, math.nan, "", f"{type(err).__name__}: {line}")

    def method_servo(Te: np.ndarray, goal: np.ndarray, gain: float) -> tuple[np.ndarray, bool]:
        return servo(Te, goal, gain, method="angle-axis")

    best, error = float("inf"), float("nan")
    for _ in range(repeats):
        start = time.perf_counter()
        _, error = resolved_rate(robot, method_servo, q0, steps)
        best = min(best, (time.perf_counter() - start) / steps)
    return RtbStep(best, steps, error, version, "")


def rtb_figures(
    rtb: RtbStep, floor_s: float, steps: dict[str, dict[str, float]]
) -> dict[str, object]:
    """bench.json's "rtb": the toolbox's step beside the floor and ours, or why none.

    Args:
        rtb: rtb_step(), measured right after the others.
        floor_s: the floor's seconds per step.
        steps: per controller, at least its "us_per_step".
    """
    out: dict[str, object] = {
        "distribution": DISTRIBUTION,
        "version": rtb.version,
        "unavailable": rtb.unavailable,
        "load_1min": os.getloadavg()[0],
        "target_over_ours": TARGET,
    }
    if rtb.s_per_step is not None:
        us = rtb.s_per_step * 1e6
        out |= {
            "us_per_step": us,
            "steps": rtb.steps,
            "final_error_m": rtb.final_error_m,
            "ratio_to_floor": rtb.s_per_step / floor_s,
            "over_ours": {name: us / s["us_per_step"] for name, s in steps.items()},
        }
    return out


def rtb_row(fig: dict) -> tuple[str, str]:
    """The bench table's row of rtb_figures(): the step, its ratios and the load, or why none."""
    if fig["unavailable"]:
        return (
            "Robotics Toolbox loop (Frankie)",
            f"not run: {fig['unavailable']} (make bench installs {fig['distribution']}); "
            "the floor ratio stands alone",
        )
    faster = ", ".join(f"{name} {x:.1f}x faster" for name, x in fig["over_ours"].items())
    return (
        f"Robotics Toolbox {fig['version']} loop (Frankie, 9 joints)",
        f"{fig['us_per_step']:.1f} us ({fig['ratio_to_floor']:.2f}x floor; {faster}; "
        f"target {fig['target_over_ours']:.0f}x; load {fig['load_1min']:.1f})",
    )


if __name__ == "__main__":  # in the toolbox's own venv: ``python rtb.py STEPS REPEATS``
    print(json.dumps(asdict(_measure(int(sys.argv[1]), int(sys.argv[2])))))
