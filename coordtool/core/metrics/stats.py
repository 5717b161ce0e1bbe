"""Sums, RMS and extremes of values given in pieces, the same bits whatever the pieces."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ChunkedSum", "RunningMaxAbs", "RunningRms"]


class ChunkedSum:
    """A sum of values given in pieces, the same whatever the pieces (numpy's within chunks).

    The values are summed CHUNK at a time in the order given, each chunk by np.sum, then
    the chunk sums one after the other: how the values are split between calls to add
    does not change a bit of the result.
    """

    CHUNK = 4096

    def __init__(self) -> None:
        self._buf = np.empty(self.CHUNK)
        self._n = 0
        self._chunks: list[float] = []
        self.count = 0

    def add(self, x: np.ndarray) -> None:
        """Append the values x (K,)."""
        self.count += x.size
        i = 0
        while i < x.size:
            k = min(self.CHUNK - self._n, x.size - i)
            self._buf[self._n : self._n + k] = x[i : i + k]
            self._n += k
            i += k
            if self._n == self.CHUNK:
                self._chunks.append(float(np.sum(self._buf)))
                self._n = 0

    @property
    def total(self) -> float:
        """The sum of every value added (0.0 for none)."""
        total = 0.0
        for c in self._chunks:
            total += c
        return total + float(np.sum(self._buf[: self._n]))


class RunningRms:
    """sqrt(sum x^2 / K) of values given in pieces (0.0 for none)."""

    def __init__(self) -> None:
        self._sum = ChunkedSum()

    def add(self, x: np.ndarray) -> None:
        self._sum.add(np.square(x))

    @property
    def value(self) -> float:
        n = self._sum.count
        return math.sqrt(self._sum.total / n) if n else 0.0


class RunningMaxAbs:
    """max |x| of values given in pieces (0.0 for none; NaN if any is NaN)."""

    def __init__(self) -> None:
        self.value = 0.0
        self._any = False

    def add(self, x: np.ndarray) -> None:
        if x.size:
            m = float(np.max(np.abs(x)))
            self.value = m if not self._any else float(np.maximum(self.value, m))
            self._any = True
