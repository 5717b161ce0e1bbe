# cython: language_level=3
# The kernels' checks of what they are given, at every entry point. Bounds checks are off
# in the loops, and Cython's typed memoryviews check only the dtype, the number of
# dimensions and the contiguity, so the extents and indices are checked here: a few
# integer compares per call, and a wrong array is a ValueError (a wrong index an IndexError), never a read or write
# out of bounds.

cdef enum:
    MAX_U = 34  # two wheels and up to 32 arm joints: the kernels' fixed-size buffers


cdef inline int need_size(Py_ssize_t got, Py_ssize_t want, str where, str name) except -1:
    """A vector of `want` values."""
    if got != want:
        raise ValueError(f"{where}: {name} has {got} values; expected {want}")
    return 0


cdef inline int need_shape(Py_ssize_t rows, Py_ssize_t cols, Py_ssize_t want_rows,
                           Py_ssize_t want_cols, str where, str name) except -1:
    """A (want_rows, want_cols) matrix."""
    if rows != want_rows or cols != want_cols:
        raise ValueError(
            f"{where}: {name} has shape ({rows}, {cols}); expected ({want_rows}, {want_cols})"
        )
    return 0


cdef inline int need_columns(Py_ssize_t rows, Py_ssize_t cols, Py_ssize_t want_rows,
                             Py_ssize_t max_cols, str where, str name) except -1:
    """A (want_rows, n) matrix with 1 <= n <= max_cols; n sets the others' sizes."""
    if rows != want_rows or not 1 <= cols <= max_cols:
        raise ValueError(
            f"{where}: {name} has shape ({rows}, {cols}); "
            f"expected ({want_rows}, n) with 1 <= n <= {max_cols}"
        )
    return 0


cdef inline int need_index(Py_ssize_t k, Py_ssize_t first, Py_ssize_t end, str where,
                           str name) except -1:
    """An index in [first, end)."""
    if not first <= k < end:
        raise IndexError(f"{where}: {name} = {k}; expected {first} <= {name} < {end}")
    return 0


cdef inline int take_pose(const double[:] p, const double[:, :] R, double* P, double* M,
                          str where) except -1:
    """P (3) = p (3,) and M (9) = R (3, 3), row-major: a pose given as two arrays."""
    cdef int i, j
    need_size(p.shape[0], 3, where, "p")
    need_shape(R.shape[0], R.shape[1], 3, 3, where, "R")
    for i in range(3):
        P[i] = p[i]
        for j in range(3):
            M[3 * i + j] = R[i, j]
    return 0
