# cython: language_level=3

cdef class RowTable:
    cdef object buf
    cdef double[:, ::1] data
    cdef readonly Py_ssize_t width, start, n
    cdef Py_ssize_t keep

    cdef double* append_row(self) except NULL
    cdef double* at(self, Py_ssize_t k) noexcept
    cpdef void release_before(self, Py_ssize_t k)
