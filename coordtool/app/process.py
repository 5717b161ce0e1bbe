"""Process-wide settings of a command: one BLAS thread, freed memory given back, no cloud I/O."""

from __future__ import annotations

import ctypes
import os
import sys

__all__ = [
    "MMAP_THRESHOLD_BYTES",
    "TRIM_THRESHOLD_BYTES",
    "command_process",
    "return_freed_memory",
    "single_threaded_blas",
    "without_cloud_filesystems",
]

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # mallopt's parameters (malloc.h)

MMAP_THRESHOLD_BYTES = 4 * 1024 * 1024
"""Blocks of this size or more a command maps from the system, and unmaps once freed."""

TRIM_THRESHOLD_BYTES = 2 * MMAP_THRESHOLD_BYTES
"""The free memory at the heap's top a command keeps (glibc's own rule: twice the mmap
threshold), so a freed block below the threshold is not given back only to be taken again."""

CLOUD_FILESYSTEMS = ("pyarrow._azurefs", "pyarrow._gcsfs", "pyarrow._hdfs", "pyarrow._s3fs")
"""pyarrow's modules of remote filesystems, which pyarrow.fs imports if it can."""


def command_process() -> None:
    """Set this process up as a coordtool command's: single_threaded_blas (before anything
    imports numpy), return_freed_memory and without_cloud_filesystems (before anything
    imports pyarrow)."""
    single_threaded_blas()
    return_freed_memory()
    without_cloud_filesystems()


def single_threaded_blas() -> None:
    """Have numpy's OpenBLAS run on this thread only, in this process and those it starts.

    coordtool's matrices are 6x9 and smaller; no BLAS call of a command is worth a thread.
    OpenBLAS starts a thread per core as numpy loads, and each spins, waiting for work,
    before it sleeps: importing numpy took 0.14-0.15 s of CPU, against 0.08 s with one
    thread (5 rounds each). OpenBLAS reads OPENBLAS_NUM_THREADS once, as it loads, so call
    this before numpy is imported; a value already set (by the user) is kept. The processes
    the command starts (sweep workers) inherit it.
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def without_cloud_filesystems() -> None:
    """Keep pyarrow from loading the libraries of its remote filesystems in this process.

    coordtool's commands read and write local files only. pyarrow.parquet imports pyarrow.fs,
    which imports its S3, GCS, Azure and HDFS filesystems when it can, and the libraries
    behind them were 21 MiB of a simulate's peak RSS (mapped pages; 22 MiB at import, side
    by side). A module set to None in sys.modules cannot be imported, and pyarrow.fs takes
    that as a build without it (asking for S3FileSystem then raises ImportError). Call it
    before pyarrow is imported; a process that wants them (a notebook) does not call it.
    """
    for name in CLOUD_FILESYSTEMS:
        sys.modules.setdefault(name, None)  # type: ignore[arg-type]


def return_freed_memory() -> None:
    """Let freed buffers go back to the system, so a long run's peak is what it holds.

    Call it before pyarrow is imported. Arrow's default pool (mimalloc) keeps what one
    Parquet write took, about 50 MB more than the system allocator (read by pyarrow when
    it is imported). glibc raises its mmap threshold as large blocks are freed (up to 32
    MiB), after which the plan's freed node blocks stay in the heap; a fixed threshold keeps
    them mapped, and unmapped once freed. It is MMAP_THRESHOLD_BYTES, with the heap's top
    trimmed past TRIM_THRESHOLD_BYTES: below it, a run's buffers that come and go (a block's
    fields, the spill's reads, each zstd chunk's output) reuse heap pages, where above a
    threshold each would be fresh pages from the system, faulted in and unmapped again.
    """
    os.environ.setdefault("ARROW_DEFAULT_MEMORY_POOL", "system")
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:  # not glibc: nothing to tune
        return
    libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
