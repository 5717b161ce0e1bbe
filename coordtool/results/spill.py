"""A streamed run's log fields kept on disk while it runs, read back window by window."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from coordtool.core.trace import ControllerTrace

__all__ = ["SPILLED_FIELDS", "SpilledRun", "TraceSpill"]

SPILLED_FIELDS = ("pose", "pose_ref", "u", "base", "q")
"""The (K, C) float fields log.mcap needs of a run besides t_s (logs.run_packer.RunSteps)."""


@dataclass(frozen=True, slots=True)
class _Rows:
    """Steps of a spilled run as a logs.run_packer.RunSteps (arrays read from the files)."""

    controller: str
    t_s: np.ndarray
    pose: np.ndarray
    pose_ref: np.ndarray
    u: np.ndarray
    base: np.ndarray
    q: np.ndarray


class SpilledRun:
    """A run's fields in files, each step's row after the previous one (a RunWindows).

    Only t_s (8 bytes a step) is in memory; window(lo, hi) reads those steps of the rest.
    """

    def __init__(
        self, controller: str, t_s: np.ndarray, files: dict[str, tuple[Path, int]]
    ) -> None:
        self.controller, self.t_s, self._files = controller, t_s, files

    def window(self, lo: int, hi: int) -> _Rows:
        """Steps lo..hi (0 <= lo < hi <= steps), read from the files."""
        if not 0 <= lo < hi <= self.t_s.size:
            raise ValueError(f"window {lo}..{hi} of {self.t_s.size} steps")
        arrays = {}
        for name, (path, width) in self._files.items():
            with path.open("rb") as f:
                f.seek(lo * width * 8)
                data = np.fromfile(f, dtype=np.float64, count=(hi - lo) * width)
            arrays[name] = data.reshape(hi - lo, width)
        return _Rows(self.controller, self.t_s[lo:hi], **arrays)


class TraceSpill:
    """Appends blocks of one controller's run to files in a folder; then a SpilledRun.

    Args:
        folder: where the files go (removed by the caller when done).
        stem: the start of their names, one per run in the folder.
    """

    def __init__(self, folder: Path, stem: str) -> None:
        self.folder, self.stem = folder, stem
        self._t: list[np.ndarray] = []
        self._out: dict[str, tuple[Path, int, IO[bytes]]] = {}

    def write(self, block: ControllerTrace) -> None:
        """Append the block's rows (a TraceSink)."""
        self._t.append(block.t_s.copy())
        for name in SPILLED_FIELDS:
            values: np.ndarray = getattr(block, name)
            if name not in self._out:
                path = self.folder / f"{self.stem}.{name}.f8"
                self._out[name] = (path, values.shape[1], path.open("wb"))
            self._out[name][2].write(np.ascontiguousarray(values, dtype=np.float64).data)

    def finish(self, controller: str) -> SpilledRun:
        """Close the files: the run (named controller) to read back."""
        for _, _, f in self._out.values():
            f.close()
        t_s = np.concatenate(self._t) if self._t else np.empty(0)
        files = {name: (path, width) for name, (path, width, _) in self._out.items()}
        return SpilledRun(controller, t_s, files)
