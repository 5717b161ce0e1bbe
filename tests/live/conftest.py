"""Fixtures for the live-recording tests: short socket paths, MCAP reading helpers."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest


@pytest.fixture
def sock_dir() -> Iterator[Path]:
    """A short directory for sockets (UNIX socket paths must fit in 108 bytes)."""
    path = Path(tempfile.mkdtemp(prefix="spnav", dir="/tmp"))
    yield path
    shutil.rmtree(path, ignore_errors=True)
