"""An operator's hand on a spaceball: the commanded twist lags each segment's target."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.hand import Hand

__all__ = ["MARK_EVERY", "HandTwists"]

MARK_EVERY = 4096  # samples between the hand's states HandTwists keeps (16 floats each)
_CURSORS = 4  # the calls' ends HandTwists goes on from: one per caller asking in order


def _args(
    starts: np.ndarray, targets: np.ndarray, bands: tuple[float, float, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (
        np.ascontiguousarray(starts, dtype=np.int64),
        np.ascontiguousarray(targets, dtype=float),
        np.asarray(bands, dtype=float),
    )


class HandTwists:
    """The twists of a hand reaching, segment after segment, its target twist: made block by
    block (core.commands.TwistRows), not held whole.

    Segment m holds samples starts[m] to starts[m + 1] (the last to the end), its target
    targets[m] (6,). At each sample, while the height or a tilt (the integral of twist 2,
    3 or 4 over dt, from zero) is beyond its band (bands: height, tilt x, tilt y) and the
    target still pushes outward, that component of the target turns back (for the rest of
    the segment); then twist += (target - twist) * smooth, and a zero target with
    |twist| < deadband reads exactly zero (kernels/hand.pyx Hand: the numbers of that loop
    in Python, bit for bit).

    Nothing is run at construction. The hand's state is kept every MARK_EVERY samples as
    the hand first passes there, and where each of the last _CURSORS calls ended: rows(a, b)
    goes on from a call that ended at a (callers ask in order: GeneratedCommands' check,
    the loop, r^d(t) and the log each do), else from the last kept state at or before a.
    The rows do not depend on the order asked: the hand is one deterministic run.

    Args:
        starts: (M,) first sample of each segment, increasing, starts[0] = 0.
        targets: (M, 6) each segment's target twist.
        samples: N, the number of samples.
        smooth: the share of (target - twist) taken each sample.
        dt: the sample period [s].
        bands: the height [m] and tilts x, y [rad] past which a target turns back.
        deadband: |twist| below which a zero target's twist reads zero.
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
        self.samples = samples
        self._marks: list[Hand] = [Hand(s, t, samples, smooth, dt, b, deadband)]
        self._ends: dict[int, Hand] = {}  # the hands where recent calls ended, by sample

    def rows(self, a: int, b: int) -> np.ndarray:
        """(b - a, 6) the twists of samples a..b (0 <= a <= b <= samples)."""
        if not 0 <= a <= b <= self.samples:
            raise ValueError(f"HandTwists.rows: samples {a}..{b} of {self.samples}")
        if a == b:
            return np.empty((0, 6))
        hand = self._ends.pop(a, None)
        if hand is None:
            hand = self._marks[min(a // MARK_EVERY, len(self._marks) - 1)].copy()
        out = np.empty((b - hand.i, 6))
        first = hand.i
        self._run(hand, out)
        self._ends[b] = hand
        if len(self._ends) > _CURSORS:
            del self._ends[next(iter(self._ends))]  # the oldest
        return out[a - first :]

    def _run(self, hand: Hand, out: np.ndarray) -> None:
        """Run hand over out's rows, keeping its state at each mark it passes first."""
        j, n = 0, out.shape[0]
        while j < n:
            if hand.i == len(self._marks) * MARK_EVERY:
                self._marks.append(hand.copy())
            stop = min(n, j + MARK_EVERY - hand.i % MARK_EVERY)
            hand.run(out[j:stop])
            j = stop
