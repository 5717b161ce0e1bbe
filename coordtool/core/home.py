"""A robot's home posture: picked away from the joint limits, checked before a run."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coordtool.core.kinematics import MobileManipulator

__all__ = [
    "LIMIT_MARGIN",
    "SINGULAR_SIGMA",
    "PostureCheck",
    "check_posture",
    "limit_margins",
    "pick_home",
]

LIMIT_MARGIN = 0.05  # a home nearer a limit than this fraction of the range is a problem
SINGULAR_SIGMA = 1e-3  # smallest singular value of J_a below which the arm is singular
_SAMPLE_MARGIN = 0.15  # candidate homes keep this fraction of each range from its limits
_MIN_HEIGHT_M = 0.2  # a picked home's end-effector is at least this high above the ground
_MIN_AHEAD_M = 0.1  # and this far ahead of the arm root, along the base's x


@dataclass(frozen=True, slots=True)
class PostureCheck:
    """What a posture looks like to `coordtool robot check`.

    Attributes:
        margins: (n,) distance of each joint to its nearest limit over its range, in [0, 0.5]
            inside the limits (negative outside, inf for a continuous joint).
        manipulability: sqrt(det(J_a J_a^T)) of the arm.
        sigma_min: smallest singular value of J_a.
        T_base_ee: (4, 4) the end-effector in the base frame (z: height above the ground).
        problems: one line per problem; empty when the posture is fit to start from.
    """

    margins: np.ndarray
    manipulability: float
    sigma_min: float
    T_base_ee: np.ndarray
    problems: tuple[str, ...]


def limit_margins(robot: MobileManipulator, q: np.ndarray) -> np.ndarray:
    """(n,) min(q - q_min, q_max - q) / (q_max - q_min); inf for an unbounded joint."""
    lo, hi = robot.q_min, robot.q_max
    span = hi - lo
    with np.errstate(invalid="ignore"):
        margin = np.minimum(q - lo, hi - q) / span
    return np.where(np.isfinite(span), margin, math.inf)


def check_posture(robot: MobileManipulator, q: np.ndarray) -> PostureCheck:
    """Margins, manipulability and end-effector height of posture q (n,), with its problems."""
    q = np.asarray(q, dtype=float)
    arm = robot.arm(q)
    sigma = np.linalg.svd(arm.J_a, compute_uv=False)
    T_base_ee = robot.T_base_arm @ arm.T_arm_ee
    margins = limit_margins(robot, q)
    problems = []
    for name, value, margin in zip(robot.joint_names, q, margins, strict=True):
        if margin < 0:
            problems.append(f"home {name} = {value:g} is outside its limits")
        elif margin < LIMIT_MARGIN:
            problems.append(
                f"home {name} = {value:g} is within {LIMIT_MARGIN:.0%} of a limit "
                f"({margin:.1%} of its range)"
            )
    if T_base_ee[2, 3] < 0:
        problems.append(f"home end-effector is {-T_base_ee[2, 3]:.3f} m below the ground")
    sigma_min = float(sigma[-1]) if sigma.size >= 6 else 0.0
    if sigma_min < SINGULAR_SIGMA:
        problems.append(
            f"home is singular (smallest singular value of J_a {sigma_min:.2g} < "
            f"{SINGULAR_SIGMA:g})"
        )
    return PostureCheck(
        margins=margins,
        manipulability=float(np.prod(sigma[:6])) if sigma.size >= 6 else 0.0,
        sigma_min=sigma_min,
        T_base_ee=T_base_ee,
        problems=tuple(problems),
    )


def _score(robot: MobileManipulator, q: np.ndarray, x_root: float) -> float:
    """Manipulability times the joints' mean closeness to mid-range; -1 if too low or behind.

    The closeness of a joint is 4 x (1 - x) (x: its position in its range, 1 at mid-range,
    0 at a limit), averaged geometrically; unbounded joints count 1.
    """
    arm = robot.arm(q)
    T = robot.T_base_arm @ arm.T_arm_ee
    if T[2, 3] < _MIN_HEIGHT_M or T[0, 3] - x_root < _MIN_AHEAD_M:
        return -1.0
    J = arm.J_a
    w = math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))
    bounded = np.isfinite(robot.q_max - robot.q_min)
    if not bounded.any():
        return w
    x = (q[bounded] - robot.q_min[bounded]) / (robot.q_max - robot.q_min)[bounded]
    return w * float(np.prod(4.0 * x * (1.0 - x)) ** (1.0 / bounded.sum()))


def pick_home(robot: MobileManipulator, samples: int = 4000, seed: int = 0) -> np.ndarray:
    """A home posture (n,): good manipulability, away from the limits, the end-effector
    above the ground and ahead of the arm root.

    A seeded random search over the middle of every joint's range (angles within
    [-pi, pi]), then a shrinking local search around the best; deterministic.

    Raises:
        ValueError: when no sampled posture has the end-effector high and ahead enough.
    """
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.q_min, -math.pi)
    hi = np.minimum(robot.q_max, math.pi)
    prismatic = np.array([k == "prismatic" for k in robot.joints.kinds], dtype=bool)
    lo[prismatic], hi[prismatic] = robot.q_min[prismatic], robot.q_max[prismatic]
    span = hi - lo
    inner_lo, inner_span = lo + _SAMPLE_MARGIN * span, (1 - 2 * _SAMPLE_MARGIN) * span
    x_root = float(robot.T_base_arm[0, 3])
    best_q, best = None, 0.0
    for _ in range(samples):
        q = inner_lo + inner_span * rng.random(span.size)
        score = _score(robot, q, x_root)
        if score > best:
            best_q, best = q, score
    if best_q is None:
        raise ValueError(
            "no posture puts the end-effector "
            f"{_MIN_HEIGHT_M} m above the ground and {_MIN_AHEAD_M} m ahead of the arm root"
        )
    step = 0.1 * inner_span
    for _ in range(samples // 10):
        q = np.clip(best_q + step * rng.standard_normal(span.size), inner_lo, inner_lo + inner_span)
        score = _score(robot, q, x_root)
        if score > best:
            best_q, best = q, score
        else:
            step *= 0.995
    return np.round(best_q, 4)
