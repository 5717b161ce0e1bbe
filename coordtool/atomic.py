"""Atomic writes: a file or folder appears whole under its name, or not at all."""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import fcntl
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = [
    "FolderBusyError",
    "atomic_dir",
    "atomic_open",
    "atomic_path",
    "folder_lock",
    "remove_dead_temps",
    "remove_stale",
    "temp_sibling",
    "write_atomic",
]

_RENAME_EXCHANGE = 2  # linux/fs.h
_AT_FDCWD = -100
_HELD: dict[Path, int] = {}  # folders this process holds the lock of -> lock file descriptor


class FolderBusyError(OSError):
    """Another live process holds the lock of an output folder."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temp_sibling(path: Path, *, directory: bool = False) -> Path:
    """A new, empty temporary file (or folder) beside ``path``: ``.<name>.<random>.tmp``.

    It is on the same file system as ``path``, so os.replace onto ``path`` is atomic; the
    leading dot keeps it out of globs such as ``part-*.parquet``. Its mode is what a plain
    open (or mkdir) would give under the current umask, not mkstemp's private 0600.
    Missing folders above ``path`` are made. The name also carries this process's id,
    ``.<name>.<pid>.<random>.tmp``, so that remove_stale knows a dead writer's.

    Raises:
        OSError: the folder of ``path`` cannot be written.
    """
    path = Path(path)
    prefix, where = f".{path.name}.{os.getpid()}.", path.parent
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
def atomic_path(path: Path, *, stale_removed: bool = False) -> Iterator[Path]:
    """A temporary sibling path to write ``path`` through; renamed onto it on success.

    For writers that take a path (pyarrow, a library's own ``open``). On an exception the
    temporary file is removed and ``path`` is left as it was.

    Args:
        path: the file to write.
        stale_removed: the caller has removed the dead writers' temporary files of the
            folder (remove_dead_temps) and is its only writer, so that the folder is not
            scanned again for this path's (remove_stale), once per write.

    Raises:
        OSError: the file cannot be written or renamed.
    """
    path = Path(path)
    if not stale_removed:
        remove_stale(path)  # a killed writer's file of this path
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


def _key(path: Path) -> Path:
    return Path(os.path.abspath(path))


def _lock_file(path: Path) -> Path:
    return path.parent / f".{path.name}.lock"


def _acquire(lock: Path) -> int:
    """An open, exclusively flock'ed descriptor of the lock file that is at ``lock`` now.

    A holder removes the file when it is done; one that locked a file removed meanwhile
    holds nothing and tries again, so two processes never both hold a lock of one path.
    """
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as err:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise FolderBusyError(
                errno.EBUSY, f"another coordtool process (pid {holder}) is writing it"
            ) from err
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)


@contextlib.contextmanager
def folder_lock(path: Path) -> Iterator[None]:
    """Hold the advisory lock of output folder ``path``: ``.<name>.lock`` beside it.

    The lock is fcntl.flock on that file, which holds the holder's pid; the kernel
    releases it when the process ends however it ends, and the holder removes the file
    when done. A second holder does not wait: it gets FolderBusyError at once. Taking
    it removes dead writers' temporary folders (remove_stale). Re-entrant in a process.

    Raises:
        FolderBusyError: another process holds it.
        OSError: the lock file cannot be made (missing parent folders are made).
    """
    key = _key(path)
    if key in _HELD:
        yield
        return
    key.parent.mkdir(parents=True, exist_ok=True)
    lock = _lock_file(key)
    fd = _acquire(lock)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _HELD[key] = fd
        try:
            remove_stale(key)
            yield
        finally:
            del _HELD[key]
            with contextlib.suppress(OSError):
                os.unlink(lock)  # while still locked: a waiting opener sees it gone
    finally:
        os.close(fd)  # releases the lock


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def remove_stale(path: Path) -> list[Path]:
    """Remove the temporary files and folders of ``path`` whose writer is dead.

    They are the hidden siblings ``.<name>.<pid>.<random>.tmp`` of temp_sibling, of a pid
    that no longer runs (a writer killed mid-write). A live writer's are never touched, and
    nothing writes into a dead one's, so no lock is needed; folder_lock and atomic_path
    call it.

    Returns:
        The files and folders removed.
    """
    path = _key(path)
    prefix = f".{path.name}."
    # the pid is the part after the name: no dot in the random part (not the file x.5's)
    return _remove_dead(path.parent, prefix, re.escape(prefix))


def remove_dead_temps(folder: Path) -> list[Path]:
    """Remove every temporary file and folder in ``folder`` whose writer is dead.

    remove_stale for every name at once, with one scan: for a folder that only coordtool
    writes (a sweep's part files), whose writer then writes with
    ``atomic_path(..., stale_removed=True)``. A missing folder holds none.

    Returns:
        The files and folders removed.
    """
    # greedy: the pid is the last number but the random part, as for remove_stale's names
    return _remove_dead(Path(folder), ".", r"\..+\.")


def _remove_dead(folder: Path, prefix: str, head: str) -> list[Path]:
    """Remove folder's entries named ``<prefix...><pid>.<random>.tmp`` of a dead pid.

    ``head`` is the pattern of the name up to the pid; ``prefix`` the text every such name
    starts with, a cheap first test.
    """
    pattern = re.compile(rf"{head}(\d+)\.[A-Za-z0-9_]+\.tmp")
    removed = []
    with contextlib.suppress(OSError), os.scandir(folder) as entries:
        for entry in entries:
            if not entry.name.startswith(prefix):  # cheap for a folder of many files
                continue
            m = pattern.fullmatch(entry.name)
            if m is None or entry.is_symlink() or _alive(int(m.group(1))):
                continue
            if entry.is_dir():
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


def _libc() -> ctypes.CDLL | None:
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name or "libc.so.6", use_errno=True)
    except OSError:
        return None


_LIBC = _libc()


def exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically with renameat2(RENAME_EXCHANGE); False if not supported.

    Raises:
        OSError: the swap is supported but failed.
    """
    fn = getattr(_LIBC, "renameat2", None)
    if fn is None:
        return False
    res = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):  # kernel or file system lacks it
        return False
    raise OSError(err, os.strerror(err), str(b))


def _carry_over(old: Path, new: Path) -> list[Path]:
    """Hard-link the old folder's files the new one lacks into it; their folders after."""
    later = []
    for entry in old.iterdir():
        target = new / entry.name
        if target.exists() or target.is_symlink():
            continue
        if entry.is_dir() and not entry.is_symlink():
            later.append(entry)
        elif entry.is_symlink():
            os.symlink(os.readlink(entry), target)
        else:
            try:
                os.link(entry, target)
            except OSError:
                shutil.copy2(entry, target)
    return later


def _replace(tmp: Path, path: Path) -> None:
    """Put folder tmp at path, as one step where the kernel allows; the old folder goes."""
    if not path.exists():
        os.rename(tmp, path)
        return
    folders = _carry_over(path, tmp)
    if exchange(tmp, path):  # tmp now holds the old folder
        old = tmp
    else:  # fallback: two renames; between them path is briefly absent, never mixed
        old = tmp.with_name(f"{tmp.name[:-4]}.old.tmp")
        os.rename(path, old)
        os.rename(tmp, path)
    for folder in folders:
        os.rename(old / folder.name, path / folder.name)
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def atomic_dir(path: Path) -> Iterator[Path]:
    """A temporary sibling folder to fill; on success it replaces ``path`` as a whole.

    Under folder_lock(path): a second writer of the same folder gets FolderBusyError,
    and dead writers' temporary folders are removed first. On success the new folder and
    ``path`` are swapped with one renameat2(RENAME_EXCHANGE) (a reader sees the old set of
    files or the new one, never a mix), then the old one is removed; where the kernel
    lacks the exchange, ``path`` is renamed aside and the new folder onto it. Files and
    folders of ``path`` that the new folder does not have (a user's notes) are kept. On
    an exception the temporary folder is removed and ``path`` is left as it was.

    Raises:
        FolderBusyError: another process is writing ``path``.
        OSError: the folder cannot be made, written or moved.
    """
    path = Path(path)
    with folder_lock(path):
        tmp = temp_sibling(path, directory=True)
        try:
            yield tmp
            for entry in tmp.iterdir():
                if entry.is_file():
                    _fsync(entry)
            _replace(tmp, path)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
