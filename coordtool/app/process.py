"""Process-wide allocator settings of a coordtool command (memory given back as freed)."""

from __future__ import annotations

import ctypes
import os

__all__ = ["return_freed_memory"]

_M_MMAP_THRESHOLD = -3  # mallopt's parameter (malloc.h)


def return_freed_memory() -> None:
    """Let freed buffers go back to the system, so a long run's peak is what it holds.

    Call it before pyarrow is imported. Arrow's default pool (mimalloc) keeps what one
    Parquet write took, about 50 MB more than the system allocator (read by pyarrow when
    it is imported). glibc raises its mmap threshold as large blocks are freed, after
    which the plan's freed node blocks stay in the heap; a fixed threshold keeps them
    mapped, and unmapped once freed.
    """
    os.environ.setdefault("ARROW_DEFAULT_MEMORY_POOL", "system")
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:  # not glibc: nothing to tune
        return
    libc.mallopt(_M_MMAP_THRESHOLD, 128 * 1024)
