# cython: language_level=3

from coordtool.kernels.rows cimport RowTable


cdef struct ProjC:
    Py_ssize_t k
    double alpha, s, dist2


cdef class Projection:
    cdef readonly Py_ssize_t k
    cdef readonly double alpha, s, dist2


cdef class Polyline:
    cdef readonly Py_ssize_t window_back, window_ahead, width
    cdef RowTable _s, _y, _dd

    cdef void append_ptr(self, double s, const double* y) except *
    cdef Projection project_ptr(self, const double* y, Py_ssize_t k_prev, double tie_tol)
    cdef int project_c(self, const double* y, Py_ssize_t k_prev, double tie_tol,
                       ProjC* out) except -1
    cdef double node_dist2_ptr(self, const double* y, Py_ssize_t k) noexcept
    cpdef tuple locate(self, double s)
    cdef Py_ssize_t locate_c(self, double s, double* alpha) except -1
    cpdef double s_at(self, Py_ssize_t k)
    cpdef void release_before(self, Py_ssize_t k)


cdef void embed_pose(const double* p, const double* R, double w_pos, double w_rot,
                     double* out) noexcept
