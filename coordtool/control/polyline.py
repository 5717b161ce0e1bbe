"""A growing piecewise-linear curve indexed by progress s, with windowed projection (eq. 15)."""

from __future__ import annotations

import numpy as np

__all__ = ["GrowingArray", "Polyline", "Projection"]


class GrowingArray:
    """Rows appended in amortised O(1); `view` is the filled part (no copy)."""

    __slots__ = ("_data", "_n")

    def __init__(self, width: int, capacity: int = 1024) -> None:
        self._data = np.empty((capacity, width))
        self._n = 0

    def append(self, row: np.ndarray | float) -> None:
        """Append one row of `width` values."""
        if self._n == self._data.shape[0]:
            grown = np.empty((2 * self._n, self._data.shape[1]))
            grown[: self._n] = self._data
            self._data = grown
        self._data[self._n] = row
        self._n += 1

    def set_last(self, row: np.ndarray | float) -> None:
        """Overwrite the last row."""
        self._data[self._n - 1] = row

    def __len__(self) -> int:
        return self._n

    @property
    def view(self) -> np.ndarray:
        """(n, width) rows appended so far."""
        return self._data[: self._n]


class Projection:
    """Where a point projects on a polyline: segment k, fraction alpha, progress s."""

    __slots__ = ("alpha", "dist2", "k", "s")

    def __init__(self, k: int, alpha: float, s: float, dist2: float) -> None:
        self.k, self.alpha, self.s, self.dist2 = k, alpha, s, dist2


class Polyline:
    """Nodes y_i (already weighted, so plain Euclidean distance is eq. 15's) at progress s_i.

    Projection is onto the segments, not only the nodes, and only within a window of
    segments around the previous result, so that it cannot jump to another part of a
    self-crossing path and costs O(window) per call, not O(length).
    """

    def __init__(self, width: int, window_back: int, window_ahead: int) -> None:
        self._s = GrowingArray(1)
        self._y = GrowingArray(width)
        self.window_back = window_back
        self.window_ahead = window_ahead

    def append(self, s: float, y: np.ndarray) -> None:
        """Append a node at progress s (non-decreasing) with weighted coordinates y."""
        self._s.append(s)
        self._y.append(y)

    def __len__(self) -> int:
        return len(self._s)

    @property
    def s(self) -> np.ndarray:
        """(n,) progress of the nodes."""
        return self._s.view[:, 0]

    @property
    def y(self) -> np.ndarray:
        """(n, width) weighted coordinates of the nodes."""
        return self._y.view

    def project(self, y: np.ndarray, k_prev: int, tie_tol: float = 1e-12) -> Projection:
        """Closest point to y on segments [k_prev - back, k_prev + ahead].

        Among points equally close (within tie_tol in squared distance, e.g. a subsystem
        that the plan keeps still over a stretch of s) the furthest along is taken, so a
        subsystem that need not move does not hold the other back.

        Args:
            y: (width,) weighted coordinates of the measured output.
            k_prev: segment of the previous projection.
        """
        n = len(self)
        S, Y = self.s, self.y
        if n == 1:
            return Projection(0, 0.0, float(S[0]), float(np.sum((Y[0] - y) ** 2)))
        lo = max(0, k_prev - self.window_back)
        hi = min(n - 1, k_prev + self.window_ahead + 1)  # segments lo .. hi-1
        A = Y[lo:hi]
        D = Y[lo + 1 : hi + 1] - A
        dd = np.einsum("ij,ij->i", D, D)
        rel = y - A
        num = np.einsum("ij,ij->i", rel, D)
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = np.where(dd > 0.0, np.clip(num / dd, 0.0, 1.0), 0.0)
        diff = rel - alpha[:, None] * D
        dist2 = np.einsum("ij,ij->i", diff, diff)
        best = dist2.min()
        j = int(np.flatnonzero(dist2 <= best + tie_tol)[-1])
        k = lo + j
        a = float(alpha[j])
        s = float(S[k] + a * (S[k + 1] - S[k]))
        return Projection(k, a, s, float(dist2[j]))

    def locate(self, s: float) -> tuple[int, float]:
        """Segment k and fraction alpha at progress s (clamped to the curve's ends)."""
        S = self.s
        n = len(S)
        if n == 1 or s <= S[0]:
            return 0, 0.0
        if s >= S[-1]:
            return n - 2, 1.0
        k = min(int(np.searchsorted(S, s, side="right")) - 1, n - 2)
        span = S[k + 1] - S[k]
        return k, float((s - S[k]) / span) if span > 0 else 0.0
