# cython: language_level=3

from coordtool.kernels.path cimport DesiredPath
from coordtool.kernels.polyline cimport Polyline


cdef class Tracker:
    cdef readonly DesiredPath path
    cdef Polyline line
    cdef readonly double w_rot, lag_tol_m
    cdef readonly Py_ssize_t k, k_front

    cdef int update_ptr(self, const double* p, const double* R, double t, double* contour,
                        double* s_ee, double* lag) except -1
