# cython: language_level=3

from coordtool.kernels.polyline cimport Polyline
from coordtool.kernels.rows cimport RowTable


cdef class DesiredPath:
    cdef readonly double rho_m, s, t_s
    cdef double _w_rot
    cdef double _p[3]
    cdef double _R[9]
    cdef RowTable _nodes
    cdef readonly Polyline polyline

    cdef void _append_node(self) except *
    cdef int _need_node(self, Py_ssize_t k, str where) except -1
    cpdef bint advance(self, const double[::1] twist, double dt) except -1
    cdef bint advance_ptr(self, const double* twist, double dt) except -1
    cdef void pose_ptr(self, Py_ssize_t k, double alpha, double* p, double* R) noexcept
    cdef void position_ptr(self, Py_ssize_t k, double alpha, double* P) noexcept
    cpdef double distance_to(self, Py_ssize_t k, double alpha, const double[:] p)
    cpdef double depart_time(self, Py_ssize_t k, double alpha)
    cpdef void release_before(self, Py_ssize_t k)
