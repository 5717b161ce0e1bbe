"""An operator's hand on a spaceball: the commanded twist lags each segment's target."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.hand import Hand

__all__ = ["MARK_EVERY", "HandTwists", "lagged_twists"]

MARK_EVERY = 4096  # samples between the hand's states HandTwists keeps (16 floats each)


def _args(
    starts: np.ndarray, targets: np.ndarray, bands: tuple[float, float, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (
        np.ascontiguousarray(starts, dtype=np.int64),
        np.ascontiguousarray(targets, dtype=float),
        np.asarray(bands, dtype=float),
    )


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
    s, t, b = _args(starts, targets, bands)
    Hand(s, t, samples, smooth, dt, b, deadband).run(out)
    return out


class HandTwists:
    """lagged_twists made block by block (core.commands.TwistRows), not held whole.

    The hand's state is kept every MARK_EVERY samples (one run over the samples at
    construction); rows(a, b) runs the hand on from the last state at or before a. The
    rows are lagged_twists' rows, bit for bit. Arguments as lagged_twists'.
    """

    def __init__(
        self,
        starts: np.ndarray,
        targets: np.ndarray,
        samples: int,
        smooth: float,
        dt: float,
        bands: tuple[float, float, float],
        deadband: float,
    ) -> None:
        s, t, b = _args(starts, targets, bands)
        hand = Hand(s, t, samples, smooth, dt, b, deadband)
        self.samples = samples
        self._marks: list[Hand] = []
        scratch = np.empty((MARK_EVERY, 6))
        for a in range(0, samples, MARK_EVERY):
            self._marks.append(hand.copy())
            hand.run(scratch[: min(MARK_EVERY, samples - a)])

    def rows(self, a: int, b: int) -> np.ndarray:
        """(b - a, 6) the twists of samples a..b (0 <= a <= b <= samples)."""
        if not 0 <= a <= b <= self.samples:
            raise ValueError(f"HandTwists.rows: samples {a}..{b} of {self.samples}")
        if a == b:
            return np.empty((0, 6))
        mark = a // MARK_EVERY
        hand = self._marks[mark].copy()
        out = np.empty((b - mark * MARK_EVERY, 6))
        hand.run(out)
        return out[a - mark * MARK_EVERY :]
