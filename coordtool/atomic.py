"""Atomic writes: a file or folder appears whole under its name, or not at all."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["atomic_dir", "atomic_open", "atomic_path", "temp_sibling", "write_atomic"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temp_sibling(path: Path, *, directory: bool = False) -> Path:
    """A new, empty temporary file (or folder) beside ``path``: ``.<name>.<random>.tmp``.

    It is on the same file system as ``path``, so os.replace onto ``path`` is atomic; the
    leading dot keeps it out of globs such as ``part-*.parquet``. Its mode is what a plain
    open (or mkdir) would give under the current umask, not mkstemp's private 0600.
    Missing folders above ``path`` are made.

    Raises:
        OSError: the folder of ``path`` cannot be written.
    """
    path = Path(path)
    prefix, where = f".{path.name}.", path.parent
    where.mkdir(parents=True, exist_ok=True)
    if directory:
        tmp = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=where))
        tmp.chmod(0o777 & ~_umask())
        return tmp
    fd, name = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=where)
    os.close(fd)
    os.chmod(name, 0o666 & ~_umask())
    return Path(name)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary sibling path to write ``path`` through; renamed onto it on success.

    For writers that take a path (pyarrow, a library's own ``open``). On an exception the
    temporary file is removed and ``path`` is left as it was.

    Raises:
        OSError: the file cannot be written or renamed.
    """
    path = Path(path)
    tmp = temp_sibling(path)
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_open(path: Path) -> Iterator[IO[bytes]]:
    """A binary file to write ``path`` through (see atomic_path).

    Raises:
        OSError: the file cannot be written or renamed.
    """
    with atomic_path(path) as tmp, tmp.open("wb") as fh:
        yield fh


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path``: readers see the old file or the whole new one.

    Raises:
        OSError: the file cannot be written; no partial file is left behind.
    """
    with atomic_open(path) as fh:
        fh.write(data)


@contextlib.contextmanager
def atomic_dir(path: Path) -> Iterator[Path]:
    """A temporary sibling folder to fill; on success it becomes ``path``.

    If ``path`` does not exist the folder is renamed onto it (atomic); if it exists, each
    entry written is renamed into it (each atomic, the set not). On an exception, or after
    the move, the temporary folder is removed.

    Raises:
        OSError: the folder cannot be made, written or moved.
    """
    path = Path(path)
    tmp = temp_sibling(path, directory=True)
    try:
        yield tmp
        for entry in tmp.iterdir():
            if entry.is_file():
                _fsync(entry)
        if not path.exists():
            os.replace(tmp, path)
            return
        for entry in sorted(tmp.iterdir()):
            os.replace(entry, path / entry.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
