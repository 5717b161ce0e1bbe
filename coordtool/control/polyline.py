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

    def append(self, row: np.ndarray | float | tuple[float, ...]) -> None:
        """Append one row of `width` values."""
        if self._n == self._data.shape[0]:
            grown = np.empty((2 * self._n, self._data.shape[1]))
            grown[: self._n] = self._data
            self._data = grown
        self._data[self._n] = row
        self._n += 1

    def set_last(self, row: np.ndarray | float | tuple[float, ...]) -> None:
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
    self-crossing path and costs O(window) per call, not O(length). Segment vectors and
    their squared lengths are kept as nodes are appended, so a call does no setup.
    """

    def __init__(self, width: int, window_back: int, window_ahead: int) -> None:
        self._s = GrowingArray(1)
        self._y = GrowingArray(width)
        self._d = GrowingArray(width)  # segment vectors y_{i+1} - y_i
        self._dd = GrowingArray(2)  # |d_i|^2 and 1 / |d_i|^2 (0 for a zero-length segment)
        self.window_back = window_back
        self.window_ahead = window_ahead

    def append(self, s: float, y: np.ndarray) -> None:
        """Append a node at progress s (non-decreasing) with weighted coordinates y."""
        if len(self._s):
            d = y - self._y.view[-1]
            dd = float(d @ d)
            self._d.append(d)
            self._dd.append((dd, 1.0 / dd if dd > 0.0 else 0.0))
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

    def _closest(self, y: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        """Squared distances (hi-lo,) and fractions of y's closest points on segments lo..hi-1."""
        rel = y - self._y.view[lo:hi]
        D = self._d.view[lo:hi]
        num = np.einsum("ij,ij->i", rel, D)
        dd = self._dd.view[lo:hi]
        alpha = np.clip(num * dd[:, 1], 0.0, 1.0)
        # |rel - alpha d|^2 without forming the difference
        dist2 = np.einsum("ij,ij->i", rel, rel) - alpha * (2.0 * num - alpha * dd[:, 0])
        return dist2, alpha

    def project(self, y: np.ndarray, k_prev: int, tie_tol: float = 1e-12) -> Projection:
        """Closest point to y on segments [k_prev - back, k_prev + ahead].

        Among points equally close (within tie_tol in squared distance, e.g. a subsystem
        that the plan keeps still over a stretch of s) the furthest along is taken, so a
        subsystem that need not move does not hold the other back.

        Args:
            y: (width,) weighted coordinates of the measured output.
            k_prev: segment of the previous projection.
        """
        n_seg = len(self) - 1
        if n_seg == 0:
            y0 = self._y.view[0]
            return Projection(0, 0.0, float(self.s[0]), float(np.sum((y0 - y) ** 2)))
        lo = max(0, k_prev - self.window_back)
        hi = min(n_seg, k_prev + self.window_ahead + 1)
        dist2, alpha = self._closest(y, lo, hi)
        j = int(np.flatnonzero(dist2 <= dist2.min() + tie_tol)[-1])
        k = lo + j
        a = float(alpha[j])
        S = self.s
        return Projection(k, a, float(S[k] + a * (S[k + 1] - S[k])), float(dist2[j]))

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
