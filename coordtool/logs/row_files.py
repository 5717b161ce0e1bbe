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

from coordtool.errors import CoordtoolError
from coordtool.logs.buffers import RowBuffer

__all__ = [
    "FILE_BLOCK_ROWS",
    "RowFile",
    "RowWriter",
    "SpillBuffer",
    "rows_buffer",
    "spill_error",
]

FILE_BLOCK_ROWS = 8192
"""Rows a SpillBuffer fills in memory before they go to its file; rows per block read back."""


def spill_error(folder: Path, err: OSError) -> CoordtoolError:
    """The one line of a temporary folder of rows that cannot be written (full, read-only).

    Raised as a CoordtoolError, not an OSError, so that a log's reader does not take it
    for a damaged log.
    """
    why = err.strerror or type(err).__name__
    return CoordtoolError(
        f"{folder}: cannot write the log's rows to this temporary folder ({why}); "
        "expected a writable folder with free space (a replay's rows go beside its "
        "result folder, others' in TMPDIR)"
    )


class RowWriter:
    """Appends (k, width) float64 rows to a file; gives the RowFile when finished."""

    def __init__(self, path: Path, width: int) -> None:
        self.path, self.width, self.n = path, width, 0
        try:
            self._f: BinaryIO | None = path.open("wb")
        except OSError as err:
            raise spill_error(path.parent, err) from err

    def write(self, rows: np.ndarray) -> None:
        """Append rows (k, width)."""
        assert self._f is not None and rows.shape[1:] == (self.width,)
        try:
            self._f.write(np.ascontiguousarray(rows, dtype=np.float64).tobytes())
        except OSError as err:
            raise spill_error(self.path.parent, err) from err
        self.n += rows.shape[0]

    def finish(self) -> RowFile:
        """Close the file: its rows, to read back."""
        if self._f is not None:
            self._f.close()
            self._f = None
        return RowFile(self.path, self.n, self.width)


class RowFile:
    """(n, width) float64 (or dtype) rows in a file, read back by index range."""

    __slots__ = ("dtype", "n", "path", "width")

    def __init__(self, path: Path, n: int, width: int, dtype: type = np.float64) -> None:
        self.path, self.n, self.width, self.dtype = path, n, width, dtype

    def __len__(self) -> int:
        return self.n

    def read(self, a: int, b: int) -> np.ndarray:
        """(b - a, width) rows a..b (clipped to the file's rows)."""
        a, b = max(0, a), min(self.n, b)
        if b <= a:
            return np.empty((0, self.width), dtype=self.dtype)
        with self.path.open("rb") as f:
            f.seek(a * self.width * 8)
            out: np.ndarray = np.fromfile(f, dtype=self.dtype, count=(b - a) * self.width)
        return out.reshape(b - a, self.width)

    def blocks(self, rows: int | None = None) -> Iterator[tuple[int, np.ndarray]]:
        """(first row, (k, width) rows) of every block of ``rows`` (FILE_BLOCK_ROWS) rows."""
        rows = FILE_BLOCK_ROWS if rows is None else rows
        with self.path.open("rb") as f:
            for a in range(0, self.n, rows):
                k = min(rows, self.n - a)
                data: np.ndarray = np.fromfile(f, dtype=self.dtype, count=k * self.width)
                yield a, data.reshape(k, self.width)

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
    """A RowBuffer whose rows and times go to files every FILE_BLOCK_ROWS rows.

    In memory stays the block being filled; ``times``, ``log_times`` and ``values`` are
    not available: the rows and times are read back with ``blocks`` (``time_blocks``).
    """

    __slots__ = ("_block", "_count", "_files", "_path", "_rows", "_spilled", "_times", "_width")

    def __init__(self, path: Path, width: int, capacity: int = 1024, expect: int = 0) -> None:
        super().__init__(0, 16)
        del capacity, expect  # the block's size is fixed
        self._path, self._width = path, width
        self._rows = FILE_BLOCK_ROWS
        self._block = np.empty((self._rows, width), dtype=np.float64)
        self._times = np.empty((self._rows, 2), dtype=np.int64)  # header stamp, log time
        self._files: tuple[BinaryIO, BinaryIO] | None = None
        self._spilled = 0  # rows in the files
        self._count = 0

    def __len__(self) -> int:
        return self._count

    def next_row(self, t_ns: int, log_ns: int | None = None) -> np.ndarray:
        k = self._count - self._spilled
        if k == self._rows:
            self._flush()
            k = 0
        self._times[k] = t_ns, t_ns if log_ns is None else log_ns
        self._count += 1
        return self._block[k]

    def _flush(self) -> None:
        try:
            if self._files is None:
                self._files = (self._path.open("wb"), self._times_path.open("wb"))
            self._files[0].write(self._block.tobytes())
            self._files[1].write(self._times.tobytes())
        except OSError as err:
            raise spill_error(self._path.parent, err) from err
        self._spilled += self._rows

    @property
    def _times_path(self) -> Path:
        return self._path.with_suffix(".times")

    def _close(self) -> None:
        if self._files is not None:
            for f in self._files:
                f.close()
            self._files = None

    def discard(self) -> None:
        """Remove the files (the rows are read back, e.g. into a RowFile of their own)."""
        self._close()
        self._path.unlink(missing_ok=True)
        self._times_path.unlink(missing_ok=True)

    def times(self) -> np.ndarray:
        raise TypeError("a SpillBuffer's times are read back with time_blocks()")

    def log_times(self) -> np.ndarray:
        raise TypeError("a SpillBuffer's times are read back with time_blocks()")

    def values(self) -> np.ndarray:
        raise TypeError("a SpillBuffer's rows are read back with blocks()")

    def time_blocks(self) -> Iterator[tuple[int, np.ndarray]]:
        """(first row, (k, 2) int64 header stamps and log times [ns]) of every block."""
        self._close()
        if self._spilled:
            yield from RowFile(self._times_path, self._spilled, 2, np.int64).blocks(self._rows)
        rest = self._count - self._spilled
        if rest:
            yield self._spilled, self._times[:rest]

    def blocks(self) -> Iterator[tuple[int, np.ndarray]]:
        """(first row, (k, width) rows) of every FILE_BLOCK_ROWS rows, in order."""
        self._close()
        if self._spilled:
            yield from RowFile(self._path, self._spilled, self._width).blocks(self._rows)
        rest = self._count - self._spilled
        if rest:
            yield self._spilled, self._block[:rest]


def rows_buffer(
    spill: Path | None, name: str, width: int, capacity: int, expect: int = 0
) -> RowBuffer:
    """A sink's buffer: in memory (spill None), else a SpillBuffer filling spill/name.rows.

    ``expect``: the rows the log's index announces (RowBuffer's hint).
    """
    if spill is None:
        return RowBuffer(width, capacity, expect)
    try:
        spill.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise spill_error(spill, err) from err
    return SpillBuffer(spill / f"{name}.rows", width, capacity, expect)
