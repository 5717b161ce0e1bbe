"""Joint limits in the controllers: a null-space push out of the limit zones, a velocity damper."""

from __future__ import annotations

import numpy as np

__all__ = ["LIMIT_BUFFER", "LimitGuard", "pinv_scale"]

LIMIT_BUFFER = 0.02  # the damper stops a joint this fraction of its range from a limit
_DAMPER_RATE = 10.0  # [1/s]: speed towards a limit at most this times the distance left


class LimitGuard:
    """Keeps the arm's joints off their limits (continuous joints are never touched).

    Null space (eq. 11's u0): with H(q) = 1/2 sum_i d_i^2, d_i how deep joint i is in the
    zone at either end of its range (the outer ``zone`` fraction of it; 0 outside the
    zones), u0 = -k grad H = k (d_i away from the limit): the classic penalty gradient of
    redundancy resolution (Liegeois 1977), zero in the middle of the range, so a posture
    away from the limits is unaffected.

    Velocity damper: a joint's speed towards a limit is at most _DAMPER_RATE times its
    distance to the buffer (LIMIT_BUFFER of its range short of the limit), so it slows
    down exponentially and never reaches the limit; inside the buffer it is pushed out.
    Both act only with gain > 0 (ControllerSettings.k_limit).
    """

    def __init__(self, q_min: np.ndarray, q_max: np.ndarray, zone: float, gain: float) -> None:
        bounded = np.isfinite(q_min) & np.isfinite(q_max)
        span = np.where(bounded, q_max - q_min, 0.0)
        self._lo = np.where(bounded, q_min, -np.inf)
        self._hi = np.where(bounded, q_max, np.inf)
        self._zone_lo = np.where(bounded, q_min + zone * span, -np.inf)
        self._zone_hi = np.where(bounded, q_max - zone * span, np.inf)
        self._stop_lo = np.where(bounded, q_min + LIMIT_BUFFER * span, -np.inf)
        self._stop_hi = np.where(bounded, q_max - LIMIT_BUFFER * span, np.inf)
        self.gain = gain
        self._zero = np.zeros(q_min.size)
        # off (a no-op, bit for bit) with gain 0
        self.active = bool(bounded.any()) and gain > 0.0

    @property
    def damper_rate(self) -> float:
        """[1/s]: a joint's speed towards a limit is at most this times the distance left."""
        return _DAMPER_RATE

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(zone_lo, zone_hi, stop_lo, stop_hi) (n,): where the zones and the buffers begin
        (infinite for an unbounded joint), for a compiled loop's copy of push and damp."""
        return self._zone_lo, self._zone_hi, self._stop_lo, self._stop_hi

    def push(self, q: np.ndarray) -> np.ndarray:
        """(n,) u0 = -gain grad H: out of the zones, zero in the middle of every range."""
        if not self.active:
            return self._zero
        below = np.minimum(q - self._zone_lo, 0.0)  # <= 0 inside the lower zone
        above = np.maximum(q - self._zone_hi, 0.0)  # >= 0 inside the upper zone
        return -self.gain * (below + above)

    def damp(self, u_arm: np.ndarray, q: np.ndarray) -> np.ndarray:
        """u_arm (n,) with each joint's speed towards a limit bounded (a copy if changed)."""
        if not self.active:
            return u_arm
        top = _DAMPER_RATE * (self._stop_hi - q)
        bottom = _DAMPER_RATE * (self._stop_lo - q)
        if (u_arm <= top).all() and (u_arm >= bottom).all():  # the methods: no numpy wrapper
            return u_arm
        return np.clip(u_arm, bottom, top)


def pinv_scale(w_wheels: float, w_joints: float, n_joints: int) -> np.ndarray:
    """(2+n,) W^-1/2 of the weighted pseudo-inverse, W = diag(w_wheels x 2, w_joints x n).

    A larger weight makes that motion dearer: the solution moves it less.
    """
    return np.concatenate([np.full(2, w_wheels**-0.5), np.full(n_joints, w_joints**-0.5)])
