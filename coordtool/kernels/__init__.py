"""Compiled inner loops of the closed loop (Cython), private to core; each checks its arrays."""

# Only core's wrappers call them (tests/test_architecture.py checks it). Every entry point
# checks the extents of its arrays and its indices (checks.pxd), besides the dtype, number
# of dimensions and contiguity that Cython's typed memoryviews check: a wrong array is a
# ValueError, never a read or write out of bounds.
