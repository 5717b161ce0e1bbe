"""A streamed run's log fields kept on disk while it runs, read back window by window."""

from __future__ import annotations

from pathlib import Path
from typing import IO

import numpy as np

from coordtool.core.trace import ControllerTrace
from coordtool.logs.run_packer import RunRows

__all__ = ["READ_BYTES", "SPILLED_FIELDS", "SpilledRun", "TraceSpill"]

SPILLED_FIELDS = ("t_s", "pose", "pose_ref", "u", "base", "q")
"""The fields log.mcap needs of a run (logs.run_packer.RunSteps): (K,) t_s, the rest (K, C)."""

READ_BYTES = 256 * 1024
"""Bytes of its widest field a spilled run reads at once: the log asks for 1,024 steps at
a time (logs.mcap_writer.WINDOW_STEPS), and a file's open, read and close cost about as much
as its rows (1,200 reads of 12-37 kB for a 600 s spaceball run); so it reads ahead."""


def _read(path: Path, width: int, lo: int, hi: int) -> np.ndarray:
    """Rows lo..hi (hi - lo, width) of a file of float rows of `width` values."""
    with path.open("rb") as f:
        f.seek(lo * width * 8)
        data = np.fromfile(f, dtype=np.float64, count=(hi - lo) * width)
    return data.reshape(hi - lo, width)


class SpilledRun:
    """A run's fields in files, each step's row after the previous one (a RunWindows).

    Nothing per step is in memory until the log is written: t_s (8 bytes a step) is read
    whole when first asked for, window(lo, hi) reads those steps of the rest and those that
    follow, up to READ_BYTES of the widest field, and gives later windows within them as
    views. So the runs spilled before the last do not add to what the last one holds while
    it runs, and the log holds at most that span of each run.
    """

    def __init__(self, controller: str, steps: int, files: dict[str, tuple[Path, int]]) -> None:
        self.controller, self.steps, self._files = controller, steps, files
        self._t_s: np.ndarray | None = None
        widest = max((width for name, (_, width) in files.items() if name != "t_s"), default=1)
        self._ahead = max(1, READ_BYTES // (8 * widest))  # steps read at once
        self._span = (0, 0)  # the steps held, read last
        self._held: dict[str, np.ndarray] = {}

    @property
    def t_s(self) -> np.ndarray:
        """(K,) every step's time [s], read from its file at the first call."""
        if self._t_s is None:
            if "t_s" in self._files:
                self._t_s = _read(*self._files["t_s"], 0, self.steps)[:, 0]
            else:
                self._t_s = np.empty(0)
        return self._t_s

    def window(self, lo: int, hi: int) -> RunRows:
        """Steps lo..hi (0 <= lo < hi <= steps), read from the files."""
        if not 0 <= lo < hi <= self.steps:
            raise ValueError(f"window {lo}..{hi} of {self.steps} steps")
        a, b = self._span
        if not a <= lo < hi <= b:
            a, b = lo, min(self.steps, max(hi, lo + self._ahead))
            self._held = {
                name: _read(path, width, a, b)
                for name, (path, width) in self._files.items()
                if name != "t_s"
            }
            self._span = (a, b)
        arrays = {name: rows[lo - a : hi - a] for name, rows in self._held.items()}
        return RunRows(self.controller, self.t_s[lo:hi], **arrays)


class TraceSpill:
    """Appends blocks of one controller's run to files in a folder; then a SpilledRun.

    Args:
        folder: where the files go (removed by the caller when done).
        stem: the start of their names, one per run in the folder.
    """

    def __init__(self, folder: Path, stem: str) -> None:
        self.folder, self.stem = folder, stem
        self.steps = 0
        self._out: dict[str, tuple[Path, int, IO[bytes]]] = {}

    def write(self, block: ControllerTrace) -> None:
        """Append the block's rows (a TraceSink)."""
        self.steps += block.steps
        for name in SPILLED_FIELDS:
            values: np.ndarray = getattr(block, name)
            if name not in self._out:
                path = self.folder / f"{self.stem}.{name}.f8"
                width = 1 if values.ndim == 1 else values.shape[1]
                self._out[name] = (path, width, path.open("wb"))
            self._out[name][2].write(np.ascontiguousarray(values, dtype=np.float64).data)

    def finish(self, controller: str) -> SpilledRun:
        """Close the files: the run (named controller) to read back."""
        for _, _, f in self._out.values():
            f.close()
        files = {name: (path, width) for name, (path, width, _) in self._out.items()}
        return SpilledRun(controller, self.steps, files)
