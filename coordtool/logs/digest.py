"""SHA-256 of a log: the file, or a ROS 2 bag folder's storage files in name order."""

from __future__ import annotations

import hashlib
from pathlib import Path

from coordtool.errors import BadLogError

__all__ = ["STORAGE_SUFFIXES", "log_sha256"]

# The files of a ROS 2 bag folder that hold its messages (metadata.yaml is left out: it
# changes when a bag is reindexed, the messages do not).
STORAGE_SUFFIXES = (".db3", ".mcap")
_CHUNK = 1 << 20


def log_sha256(path: str | Path) -> str:
    """Hex SHA-256 of a log file, or of a bag folder's .db3/.mcap files concatenated in name order.

    Raises:
        BadLogError: the path cannot be read, or a folder holds no storage file.
    """
    path = Path(path)
    files = (
        sorted(p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES and p.is_file())
        if path.is_dir()
        else [path]
    )
    if not files:
        raise BadLogError(f"{path}: bag folder holds no .db3 or .mcap file")
    digest = hashlib.sha256()
    try:
        for file in files:
            with file.open("rb") as f:
                while chunk := f.read(_CHUNK):
                    digest.update(chunk)
    except OSError as err:
        raise BadLogError(f"{path}: cannot be read ({err.strerror})") from err
    return digest.hexdigest()
