# cython: language_level=3

cdef enum:
    BLOCK_SHIFT = 10  # rows live in blocks of 1024
    BLOCK_ROWS = 1 << BLOCK_SHIFT
    BLOCK_MASK = BLOCK_ROWS - 1


cdef class RowTable:
    cdef list _blocks
    cdef double** _ptrs
    cdef Py_ssize_t _ptrs_cap
    cdef readonly Py_ssize_t width, start, n
    cdef Py_ssize_t keep

    cdef double* append_row(self) except NULL
    cdef inline double* at(self, Py_ssize_t k) noexcept:
        return self._ptrs[k >> BLOCK_SHIFT] + (k & BLOCK_MASK) * self.width
    cpdef void release_before(self, Py_ssize_t k)
