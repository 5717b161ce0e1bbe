"""Process-wide settings of a coordtool command: memory given back as freed, no cloud I/O."""

from __future__ import annotations

import ctypes
import os
import sys

__all__ = ["command_process", "return_freed_memory", "without_cloud_filesystems"]

_M_MMAP_THRESHOLD = -3  # mallopt's parameter (malloc.h)

CLOUD_FILESYSTEMS = ("pyarrow._azurefs", "pyarrow._gcsfs", "pyarrow._hdfs", "pyarrow._s3fs")
"""pyarrow's modules of remote filesystems, which pyarrow.fs imports if it can."""


def command_process() -> None:
    """Set this process up as a coordtool command's: return_freed_memory and
    without_cloud_filesystems (before anything imports pyarrow)."""
    return_freed_memory()
    without_cloud_filesystems()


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
