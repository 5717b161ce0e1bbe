"""The files of a sweep directory, and how to tell one from a result directory."""

from __future__ import annotations

from pathlib import Path

__all__ = ["PARTS_DIR", "SWEEP_FILE", "is_sweep_dir"]

SWEEP_FILE = "sweep.parquet"
PARTS_DIR = ".sweep-parts"


def is_sweep_dir(directory: Path) -> bool:
    """Whether a directory was written by ``coordtool sweep``."""
    directory = Path(directory)
    return (directory / SWEEP_FILE).is_file() or (directory / PARTS_DIR).is_dir()
