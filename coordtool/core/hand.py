"""An operator's hand on a spaceball: the commanded twist lags each segment's target."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.hand import hand_twists

__all__ = ["lagged_twists"]


def lagged_twists(
    starts: np.ndarray,
    targets: np.ndarray,
    samples: int,
    smooth: float,
    dt: float,
    bands: tuple[float, float, float],
    deadband: float,
) -> np.ndarray:
    """(samples, 6) twists of a hand reaching, segment after segment, its target twist.

    Segment m holds samples starts[m] to starts[m + 1] (the last to the end), its target
    targets[m] (6,). At each sample, while the height or a tilt (the integral of twist 2,
    3 or 4 over dt, from zero) is beyond its band (bands: height, tilt x, tilt y) and the
    target still pushes outward, that component of the target turns back (for the rest of
    the segment); then twist += (target - twist) * smooth, and a zero target with
    |twist| < deadband reads exactly zero. Compiled: the Python loop's numbers, bit for bit.

    Args:
        starts: (M,) first sample of each segment, increasing, starts[0] = 0.
        targets: (M, 6) each segment's target twist.
    """
    out = np.empty((samples, 6))
    hand_twists(
        np.ascontiguousarray(starts, dtype=np.int64),
        np.ascontiguousarray(targets, dtype=float),
        out,
        smooth,
        dt,
        np.asarray(bands, dtype=float),
        deadband,
    )
    return out
