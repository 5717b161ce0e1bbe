"""Write report files atomically (coordtool.atomic), as one clear error on failure."""

from __future__ import annotations

from pathlib import Path

from coordtool import atomic
from coordtool.errors import BadResultError

__all__ = ["write_atomic"]


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one.

    Raises:
        BadResultError: if the file cannot be written; no partial file is left behind.
    """
    try:
        atomic.write_atomic(path, data)
    except OSError as err:
        raise BadResultError(f"{path}: cannot write ({err.strerror or err})") from err
