"""Per-process caches of what sweep runs read (robots, scenarios, logs), renewed on change."""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

__all__ = ["FileStamp", "StampedCache", "file_stamp"]

FileStamp = tuple[int, int]
"""(modification time [ns], size [bytes]) of a file; (-1, -1) when it cannot be read."""

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


def file_stamp(path: str | os.PathLike[str]) -> FileStamp:
    """A file's stamp; for a folder (a ROS 2 bag) the latest time and total size of its files."""
    try:
        st = os.stat(path)
        if not os.path.isdir(path):
            return (st.st_mtime_ns, st.st_size)
        stamps = [(e.stat().st_mtime_ns, e.stat().st_size) for e in os.scandir(path)]
    except OSError:
        return (-1, -1)
    return (max([st.st_mtime_ns, *(s[0] for s in stamps)]), sum(s[1] for s in stamps))


class StampedCache(Generic[K, V]):
    """A least-recently-used cache whose entries are rebuilt once a file they came from changes.

    A Dask worker outlives a sweep (an existing cluster serves many): a robot or scenario
    edited between two sweeps must not be served from memory. Each hit costs one ``stat``
    per file of the entry.
    """

    def __init__(
        self,
        build: Callable[[K], V],
        files: Callable[[K, V], tuple[str, ...]],
        maxsize: int,
    ) -> None:
        """Args:
        build: makes the value of a key (its exceptions pass through, nothing is cached).
        files: the files a built value came from (stamped after the build).
        maxsize: entries kept.
        """
        self._build, self._files, self._maxsize = build, files, maxsize
        self._entries: OrderedDict[K, tuple[V, tuple[str, ...], tuple[FileStamp, ...]]] = (
            OrderedDict()
        )
        self._lock = threading.Lock()
        self.builds = 0

    def get(self, key: K) -> V:
        """The value of ``key``: cached while its files are unchanged, else built anew."""
        with self._lock:
            hit = self._entries.get(key)
            if hit is not None and tuple(file_stamp(p) for p in hit[1]) == hit[2]:
                self._entries.move_to_end(key)
                return hit[0]
        value = self._build(key)
        paths = self._files(key, value)
        with self._lock:
            self.builds += 1
            self._entries[key] = (value, paths, tuple(file_stamp(p) for p in paths))
            self._entries.move_to_end(key)
            while len(self._entries) > self._maxsize:
                self._entries.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every entry."""
        with self._lock:
            self._entries.clear()
