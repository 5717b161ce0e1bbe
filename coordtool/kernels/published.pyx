# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The steps whose /tf is published, followed from step to step: logs.tf_packer's chain."""

import numpy as np

from coordtool.kernels.checks cimport need_index


def follow(const long long[::1] nxt, Py_ssize_t first):
    """(P,) int64 the steps first, then from each step i on max(nxt[i], i + 1), while < N.

    Args:
        nxt: (N,) each step's next step to publish (any value: past N ends the chain).
        first: the first step, 0 <= first < N.
    """
    cdef Py_ssize_t n = nxt.shape[0], i = first, m = 0
    need_index(first, 0, n, "follow", "first")
    out = np.empty(n, dtype=np.int64)
    cdef long long[::1] steps = out
    while i < n:
        steps[m] = i
        m += 1
        i = nxt[i] if nxt[i] > i + 1 else i + 1
    return out[:m]
