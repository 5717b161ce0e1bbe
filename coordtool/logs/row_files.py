"""Rows of a log's series kept in a file rather than in memory, read back in blocks.

A SpillBuffer takes a topic's rows as a RowBuffer does, but keeps in memory only the
times (two int64 per message) and the block being filled; a RowFile holds the final
(validated, timed) rows of a series and gives them back a block or a few rows at a time.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import numpy as np

from coordtool.logs.buffers import RowBuffer

__all__ = ["FILE_BLOCK_ROWS", "RowFile", "RowWriter", "SpillBuffer", "rows_buffer"]

FILE_BLOCK_ROWS = 8192
"""Rows a SpillBuffer fills in memory before they go to its file; rows per block read back."""


class RowWriter:
    """Appends (k, width) float64 rows to a file; gives the RowFile when finished."""

    def __init__(self, path: Path, width: int) -> None:
        self.path, self.width, self.n = path, width, 0
        self._f: BinaryIO | None = path.open("wb")

    def write(self, rows: np.ndarray) -> None:
        """Append rows (k, width)."""
        assert self._f is not None and rows.shape[1:] == (self.width,)
        self._f.write(np.ascontiguousarray(rows, dtype=np.float64).tobytes())
        self.n += rows.shape[0]

    def finish(self) -> RowFile:
        """Close the file: its rows, to read back."""
        if self._f is not None:
            self._f.close()
            self._f = None
        return RowFile(self.path, self.n, self.width)


class RowFile:
    """(n, width) float64 rows in a file, read back by index range."""

    __slots__ = ("n", "path", "width")

    def __init__(self, path: Path, n: int, width: int) -> None:
        self.path, self.n, self.width = path, n, width

    def __len__(self) -> int:
        return self.n

    def read(self, a: int, b: int) -> np.ndarray:
        """(b - a, width) rows a..b (clipped to the file's rows)."""
        a, b = max(0, a), min(self.n, b)
        if b <= a:
            return np.empty((0, self.width))
        with self.path.open("rb") as f:
            f.seek(a * self.width * 8)
            out = np.fromfile(f, dtype=np.float64, count=(b - a) * self.width)
        return out.reshape(b - a, self.width)

    def blocks(self, rows: int | None = None) -> Iterator[tuple[int, np.ndarray]]:
        """(first row, (k, width) rows) of every block of rows (FILE_BLOCK_ROWS) rows, in order."""
        rows = FILE_BLOCK_ROWS if rows is None else rows
        with self.path.open("rb") as f:
            for a in range(0, self.n, rows):
                k = min(rows, self.n - a)
                yield a, np.fromfile(f, dtype=np.float64, count=k * self.width).reshape(k, -1)

    def take(self, index: np.ndarray) -> np.ndarray:
        """(M, width) the rows at index (M,), non-decreasing, read block by block."""
        out = np.empty((index.size, self.width))
        if not index.size:
            return out
        lo = 0
        for a, block in self.blocks():
            hi = int(np.searchsorted(index, a + block.shape[0], side="left"))
            if hi > lo:
                out[lo:hi] = block[index[lo:hi] - a]
                lo = hi
            if lo == index.size:
                break
        return out


class SpillBuffer(RowBuffer):
    """A RowBuffer whose rows go to a file every FILE_BLOCK_ROWS rows; times stay in memory.

    ``values`` is not available: the rows are read back with ``blocks``.
    """

    __slots__ = ("_block", "_file", "_path", "_rows", "_spilled", "_width")

    def __init__(self, path: Path, width: int, capacity: int = 1024, expect: int = 0) -> None:
        super().__init__(0, capacity, expect)
        self._path, self._width = path, width
        self._rows = FILE_BLOCK_ROWS
        self._block = np.empty((self._rows, width), dtype=np.float64)
        self._file: BinaryIO | None = None
        self._spilled = 0  # rows in the file

    def next_row(self, t_ns: int, log_ns: int | None = None) -> np.ndarray:
        n = len(self)
        super().next_row(t_ns, log_ns)
        k = n - self._spilled
        if k == self._rows:
            self._flush()
            k = 0
        return self._block[k]

    def _flush(self) -> None:
        if self._file is None:
            self._file = self._path.open("wb")
        self._file.write(self._block.tobytes())
        self._spilled += self._rows

    def discard(self) -> None:
        """Remove the file (the rows are read back, e.g. into a RowFile of their own)."""
        if self._file is not None:
            self._file.close()
            self._file = None
        self._path.unlink(missing_ok=True)

    def values(self) -> np.ndarray:
        raise TypeError("a SpillBuffer's rows are read back with blocks()")

    def blocks(self) -> Iterator[tuple[int, np.ndarray]]:
        """(first row, (k, width) rows) of every FILE_BLOCK_ROWS rows, in order."""
        if self._file is not None:
            self._file.close()
            self._file = None
        if self._spilled:
            yield from RowFile(self._path, self._spilled, self._width).blocks(self._rows)
        rest = len(self) - self._spilled
        if rest:
            yield self._spilled, self._block[:rest]


def rows_buffer(
    spill: Path | None, name: str, width: int, capacity: int, expect: int = 0
) -> RowBuffer:
    """A sink's buffer: in memory (spill None), else a SpillBuffer filling spill/name.rows.

    ``expect``: the rows the log's index announces (RowBuffer's hint).
    """
    if spill is None or width == 0:
        return RowBuffer(width, capacity if width else 16, expect if width else 0)
    spill.mkdir(parents=True, exist_ok=True)
    return SpillBuffer(spill / f"{name}.rows", width, capacity, expect)
