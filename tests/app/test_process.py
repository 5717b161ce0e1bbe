"""A command's heap policy takes effect (app.process.return_freed_memory), in fresh processes."""

from __future__ import annotations

import subprocess
import sys

_HEAP = """
import ctypes, sys
from coordtool.app import process

class Mallinfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in (
        "arena", "ordblks", "smblks", "hblks", "hblkhd",
        "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]

libc = ctypes.CDLL("libc.so.6")
libc.mallinfo2.restype = Mallinfo2
if sys.argv[1] == "command":
    process.return_freed_memory()
size = process.MMAP_THRESHOLD_BYTES
mapped = libc.mallinfo2().hblkhd
below = bytearray(size // 2)
below_mapped = libc.mallinfo2().hblkhd - mapped
at = bytearray(size)
at_mapped = libc.mallinfo2().hblkhd - mapped
del below
kept = libc.mallinfo2().keepcost
print(below_mapped, at_mapped, kept)
"""


def _heap(kind: str) -> tuple[int, int, int]:
    """In a fresh process (kind "command": after return_freed_memory; "plain": glibc's
    defaults): bytes mapped for a block of half the threshold, then for one of the
    threshold, and the free bytes kept at the heap's top once the first is freed."""
    done = subprocess.run(
        [sys.executable, "-c", _HEAP, kind], capture_output=True, text=True, timeout=60, check=True
    )
    below, at, kept = (int(v) for v in done.stdout.split())
    return below, at, kept


def test_blocks_below_the_threshold_come_from_the_heap_and_stay_there() -> None:
    """A command keeps blocks under MMAP_THRESHOLD_BYTES in the heap and keeps them once
    freed (TRIM_THRESHOLD_BYTES); glibc's defaults (a 128 KiB threshold until blocks are
    freed, a heap trimmed past 128 KiB) map the first and give it back, so the check can fail."""
    from coordtool.app.process import MMAP_THRESHOLD_BYTES

    below, at, kept = _heap("command")
    assert below == 0
    assert at >= MMAP_THRESHOLD_BYTES
    assert kept >= MMAP_THRESHOLD_BYTES // 2
    plain_below, _, plain_kept = _heap("plain")
    assert plain_below >= MMAP_THRESHOLD_BYTES // 2
    assert plain_kept < MMAP_THRESHOLD_BYTES // 2
