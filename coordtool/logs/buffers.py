"""Growing numpy buffers that samples are appended to while a log streams past."""

from __future__ import annotations

import numpy as np

__all__ = ["RowBuffer"]


class RowBuffer:
    """Times (int64 ns: header stamp and log time) and fixed-width float64 rows, grown by doubling.

    Memory is bounded by the rows kept, not by the size of the log.
    """

    __slots__ = ("_expect", "_n", "log_ns", "rows", "t_ns")

    def __init__(self, width: int, capacity: int = 1024, expect: int = 0) -> None:
        """``expect``: the rows an index announces, a hint: a full buffer grows to it (at
        most doubling) while it is more, so an honest hint leaves no unused rows."""
        capacity = max(int(capacity), 16)
        self._expect = int(expect)
        self.t_ns = np.empty(capacity, dtype=np.int64)
        self.log_ns = np.empty(capacity, dtype=np.int64)
        self.rows = np.empty((capacity, width), dtype=np.float64)
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def next_row(self, t_ns: int, log_ns: int | None = None) -> np.ndarray:
        """Append a sample and return its (width,) row view for the caller to fill.

        Args:
            t_ns: its header stamp [ns] (0 when unset or absent).
            log_ns: its log time [ns]; t_ns when None.
        """
        n = self._n
        if n == self.t_ns.size:
            size = min(2 * n, self._expect) if self._expect > n else 2 * n
            self.t_ns = np.resize(self.t_ns, size)
            self.log_ns = np.resize(self.log_ns, size)
            self.rows = np.resize(self.rows, (size, self.rows.shape[1]))
        self.t_ns[n] = t_ns
        self.log_ns[n] = t_ns if log_ns is None else log_ns
        self._n = n + 1
        return self.rows[n]

    def append(self, t_ns: int, row: np.ndarray | list[float] | tuple[float, ...]) -> None:
        """Append one sample: a time [ns] and a (width,) row."""
        self.next_row(t_ns)[:] = row

    def times(self) -> np.ndarray:
        """(N,) sample times (header stamps) [ns], a view."""
        return self.t_ns[: self._n]

    def log_times(self) -> np.ndarray:
        """(N,) log times [ns], a view."""
        return self.log_ns[: self._n]

    def values(self) -> np.ndarray:
        """(N, width) rows, a view."""
        return self.rows[: self._n]
