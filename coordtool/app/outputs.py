"""Every output path a command takes (--out, --html, --png), checked by one policy up front."""

from __future__ import annotations

import os
from enum import Enum
from pathlib import Path

from coordtool.errors import BadConfigError

__all__ = ["OutKind", "check_out"]


class OutKind(Enum):
    """What a command writes at an output path."""

    FILE = "a file"
    FOLDER = "a folder"


def _nearest_existing(path: Path) -> Path:
    """path itself or its nearest ancestor that exists (the cwd for a relative path)."""
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path.cwd()


def check_out(path: Path, flag: str, kind: OutKind, example: str) -> Path:
    """Check an output path before any work, so that a bad one costs nothing.

    The policy, the same for every command: the path may exist if it is of the kind
    written (a file is replaced, a folder's files are replaced); missing parent folders
    are made when the output is written (not now: a failed run leaves nothing behind);
    the nearest existing folder must be writable.

    Args:
        path: the output path.
        flag: the option that named it, for the message (e.g. ``--out``).
        kind: what is written there.
        example: a name of the kind expected, for the message (e.g. ``report.html``).

    Returns:
        The path, unchanged.

    Raises:
        BadConfigError: one line naming the flag, the path and what was expected.
    """
    path = Path(path)
    if kind is OutKind.FILE and path.is_dir():
        raise BadConfigError(f"{flag} {path}: is a folder; expected a file such as {example}")
    if kind is OutKind.FOLDER and path.exists() and not path.is_dir():
        raise BadConfigError(f"{flag} {path}: is a file; expected a folder such as {example}")
    parent = _nearest_existing(path.parent)
    if not parent.is_dir():
        raise BadConfigError(f"{flag} {path}: {parent} is a file; expected a folder")
    for folder in (parent, path) if kind is OutKind.FOLDER and path.is_dir() else (parent,):
        if not os.access(folder, os.W_OK | os.X_OK):
            raise BadConfigError(f"{flag} {path}: folder {folder} is not writable")
    return path
