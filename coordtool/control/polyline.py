"""Growing tables indexed by progress s: node rows and the projection polyline (eq. 15)."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.polyline import Polyline, Projection

__all__ = ["GrowingArray", "Polyline", "Projection"]


class GrowingArray:
    """Rows appended in amortised O(1), addressed by global index (0 = first ever appended).

    Rows before the mark set by release_before may be dropped when the buffer is full,
    instead of growing it, so memory follows the span still in use.
    """

    __slots__ = ("_data", "_keep", "_n", "start")

    def __init__(self, width: int, capacity: int = 1024) -> None:
        self._data = np.empty((capacity, width))
        self._n = 0
        self._keep = 0
        self.start = 0  # global index of the buffer's first row

    def append(self, row: np.ndarray | float | tuple[float, ...]) -> None:
        """Append one row of `width` values."""
        used = self._n - self.start
        if used == self._data.shape[0]:
            drop = self._keep - self.start
            if 2 * drop >= used:  # at least half is released: slide the rest to the front
                self._data[: used - drop] = self._data[drop:used]
                self.start += drop
            else:
                grown = np.empty((2 * used, self._data.shape[1]))
                grown[:used] = self._data[:used]
                self._data = grown
        self._data[self._n - self.start] = row
        self._n += 1

    def release_before(self, k: int) -> None:
        """Rows before global index k will not be asked for again."""
        self._keep = max(self._keep, min(k, self._n - 1))

    def row(self, k: int) -> np.ndarray:
        """Row k (global index), a view."""
        return self._data[k - self.start]

    def __len__(self) -> int:
        return self._n

    @property
    def view(self) -> np.ndarray:
        """(n, width) rows kept, from global index `start` (no copy)."""
        return self._data[: self._n - self.start]

    @property
    def last(self) -> np.ndarray:
        """The newest row, a view."""
        return self._data[self._n - 1 - self.start]
