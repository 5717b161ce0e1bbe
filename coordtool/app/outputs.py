"""Every output path a command takes (--out, --html, --png), checked by one policy up front."""

from __future__ import annotations

import contextlib
import itertools
import os
import tempfile
from collections.abc import Iterator, Sequence
from enum import Enum
from pathlib import Path

from coordtool.errors import BadConfigError

__all__ = ["OutKind", "check_not_input", "check_out", "made_parents"]

# room a name needs beside it: the temporary ``.<name>.<pid>.<random>.tmp`` and ``.lock``
_TEMP_OVERHEAD = 40
_NAME_MAX = 255  # bytes of one name on Linux's file systems (ext4, xfs, btrfs, tmpfs)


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
    are made by the command (made_parents, which removes them again if it fails), not
    here; the nearest existing folder must be writable.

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
    if not str(path).strip() or Path(path).name in ("", ".", ".."):
        raise BadConfigError(
            f"{flag} {str(path)!r}: expected a {kind.name.lower()} name such as {example} "
            "(not empty, '.' or '..')"
        )
    path = Path(path)
    for part in path.parts:  # before any stat: a name too long is ENAMETOOLONG there
        size = len(os.fsencode(part))
        room = _NAME_MAX - (_TEMP_OVERHEAD if part == path.name else 0)
        if size > room:
            raise BadConfigError(
                f"{flag} {part[:40]}...: a name of {size} bytes; expected at most {room} "
                "(the file system's limit, less the room of a temporary sibling)"
            )
    try:
        _check_kind(path, flag, kind, example)
    except OSError as err:
        raise BadConfigError(f"{flag} {path}: cannot be used ({err.strerror or err})") from err
    return path


@contextlib.contextmanager
def made_parents(path: Path | None, flag: str) -> Iterator[None]:
    """Make the missing folders above an output path; remove them again if the body fails.

    A failed command leaves no empty folders behind: only the folders made here are
    removed, deepest first, and only while empty (rmdir fails harmlessly on one that
    another process has put something in meanwhile). On success they stay.

    Args:
        path: the output path (checked by check_out), or None: nothing to make.
        flag: the option that named it, for the message.

    Raises:
        BadConfigError: a folder cannot be made (naming the flag, the path and the folder).
    """
    made: list[Path] = []
    try:
        missing = [] if path is None else itertools.takewhile(_absent, Path(path).parents)
        for folder in reversed(list(missing)):  # from the nearest existing one down
            try:
                folder.mkdir()
            except FileExistsError:  # another process made it: not ours to remove
                continue
            except OSError as err:
                raise BadConfigError(
                    f"{flag} {path}: cannot make folder {folder} ({err.strerror or err})"
                ) from err
            made.append(folder)
        yield
    except BaseException:
        for folder in reversed(made):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def _absent(path: Path) -> bool:
    return not path.exists()


def _check_kind(path: Path, flag: str, kind: OutKind, example: str) -> None:
    if kind is OutKind.FILE and path.is_dir():
        raise BadConfigError(f"{flag} {path}: is a folder; expected a file such as {example}")
    if kind is OutKind.FOLDER and path.exists() and not path.is_dir():
        raise BadConfigError(f"{flag} {path}: is a file; expected a folder such as {example}")
    parent = _nearest_existing(path.parent)
    if not parent.is_dir():
        raise BadConfigError(f"{flag} {path}: {parent} is a file; expected a folder")
    for folder in (parent, path) if kind is OutKind.FOLDER and path.is_dir() else (parent,):
        if not os.access(folder, os.W_OK | os.X_OK) or not _can_create(folder):
            raise BadConfigError(f"{flag} {path}: folder {folder} is not writable")


def _can_create(folder: Path) -> bool:
    """Whether a file can be made in folder: access() passes root on a read-only mount or /proc."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def check_not_input(path: Path, flag: str, inputs: Sequence[Path]) -> None:
    """Refuse an output path that is a file of one of the input folders the command reads.

    A file the command writes beside its inputs is fine (``report runs/a --html
    runs/a/report.html``); overwriting one of them (``--html runs/a/metrics.json``) is not.

    Raises:
        BadConfigError: one line naming the flag, the path and the input.
    """
    target = Path(os.path.abspath(path))
    for folder in inputs:
        where = Path(os.path.abspath(folder))
        inside = target == where or where in target.parents
        if inside and target.exists() and target.suffix.lower() not in (".html", ".htm"):
            raise BadConfigError(
                f"{flag} {path}: is a file of the input {folder}; "
                "expected a new file such as report.html"
            )
