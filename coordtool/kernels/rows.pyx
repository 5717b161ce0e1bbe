# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Rows appended in O(1), by global index, in blocks that are freed once released."""

import numpy as np

from libc.stdlib cimport free, realloc


cdef class RowTable:
    """A growing (n, width) table of floats addressed by global row index (0 = first ever).

    Rows live in blocks of BLOCK_ROWS, so appending never copies what is there and the
    table needs no room beyond one block. Blocks whose rows all lie before the mark set
    by release_before are freed: memory follows the span still in use.
    """

    def __cinit__(self):
        self._ptrs = NULL
        self._ptrs_cap = 0

    def __init__(self, Py_ssize_t width):
        if width < 1:
            raise ValueError(f"RowTable: width {width}; expected >= 1")
        self.width = width
        self.start = self.n = self.keep = 0
        self._blocks = []

    def __dealloc__(self):
        free(self._ptrs)

    cdef double* append_row(self) except NULL:
        """Room for one more row; returns it (stays valid until its block is released)."""
        cdef Py_ssize_t b = self.n >> BLOCK_SHIFT
        cdef double** grown
        cdef double[:, ::1] data
        if b == len(self._blocks):
            if b == self._ptrs_cap:
                grown = <double**> realloc(self._ptrs, 2 * (b + 1) * sizeof(double*))
                if grown == NULL:
                    raise MemoryError()
                self._ptrs, self._ptrs_cap = grown, 2 * (b + 1)
            block = np.empty((BLOCK_ROWS, self.width))
            data = block
            self._blocks.append(block)
            self._ptrs[b] = &data[0, 0]
        self.n += 1
        return self.at(self.n - 1)

    cpdef void release_before(self, Py_ssize_t k):
        """Rows before global index k will not be asked for again."""
        cdef Py_ssize_t b
        if k <= self.keep:
            return
        self.keep = min(k, self.n - 1)
        for b in range(self.start >> BLOCK_SHIFT, self.keep >> BLOCK_SHIFT):
            self._blocks[b] = None
            self._ptrs[b] = NULL
        self.start = (self.keep >> BLOCK_SHIFT) << BLOCK_SHIFT

    def append(self, const double[::1] row):
        """Append one row of `width` values."""
        if row.shape[0] != self.width:
            raise ValueError(f"RowTable.append: row has {row.shape[0]} values; expected {self.width}")
        cdef double* out = self.append_row()
        cdef Py_ssize_t j
        for j in range(self.width):
            out[j] = row[j]

    def row(self, Py_ssize_t k):
        """Row k (global index, at or after `start`), a view."""
        if not self.start <= k < self.n:
            raise IndexError(f"row {k}: kept rows are {self.start}..{self.n - 1}")
        return self._blocks[k >> BLOCK_SHIFT][k & BLOCK_MASK]

    def __len__(self):
        return self.n

    @property
    def capacity(self):
        """Rows the kept blocks hold."""
        return BLOCK_ROWS * (len(self._blocks) - (self.start >> BLOCK_SHIFT))

    @property
    def view(self):
        """(n - start, width) the rows kept, from global index `start` (a copy)."""
        live = self._blocks[self.start >> BLOCK_SHIFT :]
        if not live:
            return np.empty((0, self.width))
        return np.concatenate(live)[: self.n - self.start]

    @property
    def last(self):
        """The newest row, a view."""
        return self.row(self.n - 1)
