"""What the robot measured at one instant: the base pose, its travelled distance, the joints."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Measurement"]


class Measurement(NamedTuple):
    """Measured outputs of the robot at one instant.

    Immutable. A NamedTuple rather than a frozen dataclass: one is made at every control
    step, and a frozen dataclass costs several times more to make.

    Attributes:
        base: (3,) base pose (x_b [m], y_b [m], theta_b [rad], unwrapped) in the world.
        d_b: signed distance the base has travelled [m] (r_b = [d_b, theta_b]).
        q: (n,) arm joint positions [rad].
    """

    base: np.ndarray
    d_b: float
    q: np.ndarray
