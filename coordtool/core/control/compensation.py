"""The compensated controller's helper math (theory.md C1-C8): pure functions on arrays."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coordtool.errors import BadConfigError

__all__ = [
    "BasePoses",
    "CatchUpSettings",
    "base_transform",
    "corrected_arm_pose",
    "next_lead",
    "pose_error",
    "saturate_whole",
    "twist_between",
]


@dataclass(frozen=True, slots=True)
class CatchUpSettings:
    """The bounded catch-up of progress (C5), the compensated controller's own constants.

    Attributes:
        lead_max_m: the largest lead l of the reference over s* [m of s]: how far the
            end-effector may run ahead of the slower subsystem's progress (the arm's reach
            it may use), and the bound on the extra drive of the base's feedback (k_b l).
        lead_rate_mps: the lead grows by at most this per second [m/s], so the reference
            runs at most this much faster than the robot progresses.
        still_m: a subsystem whose measured output moved less than this over a step
            (base: |d_b| + rho |theta_b|; arm: the largest joint change, in rad) has not
            moved: the lead does not grow then (no windup when blocked).
        reach_grow, reach_shrink: the lead grows only while the arm's manipulability is at
            least reach_grow times its initial one, and shrinks while it is below
            reach_shrink times it (the arm's reach is spent: give it back).
    """

    lead_max_m: float = 0.05
    lead_rate_mps: float = 0.1
    still_m: float = 1e-7
    reach_grow: float = 0.2
    reach_shrink: float = 0.1

    def __post_init__(self) -> None:
        for name in ("lead_max_m", "lead_rate_mps", "still_m", "reach_grow", "reach_shrink"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise BadConfigError(f"catch-up {name} = {value}: expected a number >= 0")


def next_lead(
    lead_prev_m: float, s_op: float, s_star: float, lead_max_m: float, change_m: float
) -> float:
    """The lead l_k of the reference over s* (C5): max(0, min(l_max, s_op - s*, l_(k-1) + dl)).

    Bounded, never beyond the operator's progress; the caller's change is +lead_rate dt
    (both subsystems moving, the arm well conditioned), 0 (one stands still: no windup)
    or -lead_rate dt (the arm near a singularity: give its reach back).

    Args:
        lead_prev_m: l_(k-1) [m].
        s_op: the operator's progress at this instant (the desired path's length) [m].
        s_star: the robot's progress min(s_b, s_a) [m].
        change_m: the change of this step [m].
    """
    lead = min(lead_max_m, s_op - s_star, lead_prev_m + change_m)
    return lead if lead > 0.0 else 0.0


def pose_error(p_d: np.ndarray, R_d: np.ndarray, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(6,) [p_d - p; log3(R_d R^T)]: the pose error of eq. 12, world-aligned."""
    return np.concatenate((p_d - p, pin.log3(R_d @ R.T)))


def twist_between(
    p0: np.ndarray, R0: np.ndarray, p1: np.ndarray, R1: np.ndarray, dt_s: float
) -> np.ndarray:
    """(6,) the constant twist [v; w] (world-aligned) that takes pose 0 to pose 1 in dt_s (C4)."""
    return pose_error(p1, R1, p0, R0) / dt_s


def saturate_whole(u: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, float]:
    """Scale the whole command u (m,) by one factor so that |u_i| <= limits_i for every i (C6).

    One factor for wheels and joints together keeps the direction of u, so the
    end-effector twist J_m u keeps its direction (scaled), and the base's and the arm's
    shares of it stay in proportion.

    Returns:
        (the scaled command (a copy when scaled), the factor in (0, 1]).
    """
    ratio = float(np.max(np.abs(u) / limits))
    if ratio > 1.0:
        return u / ratio, 1.0 / ratio
    return u, 1.0


def base_transform(base: np.ndarray) -> np.ndarray:
    """T_world_base (4, 4) of the base pose (x_b, y_b, theta_b)."""
    c, s = math.cos(base[2]), math.sin(base[2])
    T = np.eye(4)
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -s, s, c
    T[0, 3], T[1, 3] = base[0], base[1]
    return T


def corrected_arm_pose(
    base_plan: np.ndarray, base_meas: np.ndarray, T_base_arm: np.ndarray, T_arm_ee: np.ndarray
) -> np.ndarray:
    """The arm's pose with the base's deviation from its plan removed (C3), (4, 4).

    T = (T_world_base(base_plan) T_base_arm)^-1 T_world_base(base_meas) T_base_arm T_arm_ee:
    the arm pose that puts the end-effector where it is in the world, had the base been
    where its plan has it. With the base on its plan it is T_arm_ee.
    """
    T_wa_plan = base_transform(base_plan) @ T_base_arm
    T_wa_meas = base_transform(base_meas) @ T_base_arm
    return np.linalg.solve(T_wa_plan, T_wa_meas @ T_arm_ee)


class BasePoses:
    """The plan's base poses (x_b, y_b, theta_b) per node, by the nodes' global index.

    The plan's own table keeps r_b = [d_b, theta_b] (eq. 14), which cannot say where the
    base is in the plane; the deviation of C3 needs the planned position too. Nodes
    before a released index are dropped (memory follows the span in use).
    """

    def __init__(self, capacity: int = 1024) -> None:
        self._buf = np.empty((max(capacity, 2), 3))
        self._start = 0  # global index of row 0
        self._n = 0  # rows in use

    def __len__(self) -> int:
        return self._start + self._n

    def append(self, pose: np.ndarray) -> None:
        """Append the next node's planned base pose (3,)."""
        if self._n == self._buf.shape[0]:
            grown = np.empty((2 * self._buf.shape[0], 3))
            grown[: self._n] = self._buf[: self._n]
            self._buf = grown
        self._buf[self._n] = pose
        self._n += 1

    def at(self, k: int, alpha: float) -> np.ndarray:
        """(3,) pose at fraction alpha of the segment from node k (linear; the last node held)."""
        i = k - self._start
        if not 0 <= i < self._n:
            raise IndexError(f"BasePoses: node {k} not in [{self._start}, {len(self)})")
        if i + 1 >= self._n or alpha <= 0.0:
            return self._buf[i].copy()
        a = min(alpha, 1.0)
        return (1.0 - a) * self._buf[i] + a * self._buf[i + 1]

    def release_before(self, k: int) -> None:
        """Nodes before k will not be asked for again."""
        drop = min(k - self._start, self._n - 1)
        if drop <= self._buf.shape[0] // 2:
            return  # compact only when at least half the buffer would be freed
        self._buf[: self._n - drop] = self._buf[drop : self._n].copy()
        self._start += drop
        self._n -= drop
