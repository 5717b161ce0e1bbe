# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Rows appended in amortised O(1), by global index, with released rows reused."""

import numpy as np


cdef class RowTable:
    """A growing (n, width) table of floats addressed by global row index (0 = first ever).

    Rows before the mark set by release_before may be dropped when the buffer is full,
    instead of growing it: at least half of it must be released to slide the rest to the
    front, so appending stays amortised O(1) and memory follows the span still in use.
    """

    def __init__(self, Py_ssize_t width, Py_ssize_t capacity=1024):
        self.width = width
        self.start = self.n = self.keep = 0
        self.buf = np.empty((max(capacity, 1), width))
        self.data = self.buf

    cdef double* append_row(self) except NULL:
        """Room for one more row; returns it (valid until the next append)."""
        cdef Py_ssize_t used = self.n - self.start, drop = self.keep - self.start
        if used == self.data.shape[0]:
            if 2 * drop >= used:
                self.buf[: used - drop] = self.buf[drop:used]
                self.start += drop
            else:
                grown = np.empty((2 * used, self.width))
                grown[:used] = self.buf[:used]
                self.buf = grown
                self.data = grown
        self.n += 1
        return &self.data[self.n - 1 - self.start, 0]

    cdef double* at(self, Py_ssize_t k) noexcept:
        """Row k (global index)."""
        return &self.data[k - self.start, 0]

    cpdef void release_before(self, Py_ssize_t k):
        """Rows before global index k will not be asked for again."""
        if k > self.keep:
            self.keep = min(k, self.n - 1)

    def append(self, const double[::1] row):
        """Append one row of `width` values."""
        cdef double* out = self.append_row()
        cdef Py_ssize_t j
        for j in range(self.width):
            out[j] = row[j]

    def row(self, Py_ssize_t k):
        """Row k (global index), a view."""
        return self.buf[k - self.start]

    def __len__(self):
        return self.n

    @property
    def capacity(self):
        """Rows the buffer holds before it slides or grows."""
        return self.data.shape[0]

    @property
    def view(self):
        """(n, width) rows kept, from global index `start` (no copy)."""
        return self.buf[: self.n - self.start]

    @property
    def last(self):
        """The newest row, a view."""
        return self.buf[self.n - 1 - self.start]
