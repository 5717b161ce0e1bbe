"""Write report files atomically (temp file + rename), refusing missing folders."""

from __future__ import annotations

from pathlib import Path

from coordtool import atomic
from coordtool.errors import BadResultError

__all__ = ["check_output_dir", "check_output_file", "write_atomic"]


def check_output_file(path: Path) -> Path:
    """Check that ``path`` can be written as a file: its folder exists, it is no folder.

    Returns:
        The path, unchanged.

    Raises:
        BadResultError: naming the path and what is wrong.
    """
    parent = path.parent
    if not parent.is_dir():
        raise BadResultError(f"{path}: folder {parent} does not exist; create it first")
    if path.is_dir():
        raise BadResultError(f"{path}: is a folder; expected a file name such as report.html")
    return path


def check_output_dir(path: Path) -> Path:
    """Check that ``path`` is or can become a folder: it is no file, its parent exists.

    Raises:
        BadResultError: naming the path and what is wrong.
    """
    if path.exists() and not path.is_dir():
        raise BadResultError(f"{path}: is a file; expected a folder for the PNG figures")
    if not path.exists() and not path.parent.is_dir():
        raise BadResultError(f"{path}: folder {path.parent} does not exist; create it first")
    return path


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one.

    Raises:
        BadResultError: if the file cannot be written; no partial file is left behind.
    """
    check_output_file(path)
    try:
        atomic.write_atomic(path, data)
    except OSError as err:
        raise BadResultError(f"{path}: cannot write ({err.strerror or err})") from err
