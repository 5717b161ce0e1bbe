"""How well a real-time loop kept its schedule: wake-up lateness, compute time, overruns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TimingRecorder", "TimingStats"]


@dataclass(frozen=True, slots=True)
class TimingStats:
    """Schedule statistics of a session.

    Attributes:
        steps: control steps taken.
        period_s: the control period.
        late_mean_s, late_p99_s, late_max_s: how long after its deadline a step woke.
        compute_mean_s, compute_max_s: time from waking to the end of a step.
        overruns: steps that ended after the next step's deadline.
        resyncs: stalls after which the schedule was restarted.
    """

    steps: int
    period_s: float
    late_mean_s: float
    late_p99_s: float
    late_max_s: float
    compute_mean_s: float
    compute_max_s: float
    overruns: int
    resyncs: int


class TimingRecorder:
    """Collects per-step lateness and compute time."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._late: list[float] = []
        self._compute: list[float] = []
        self.overruns = 0
        self.resyncs = 0

    def step(self, late_s: float, compute_s: float) -> None:
        """One step woke late_s after its deadline and took compute_s."""
        self._late.append(late_s)
        self._compute.append(compute_s)
        if late_s + compute_s > self.period_s:
            self.overruns += 1

    def resync(self) -> None:
        """The schedule restarted after a stall."""
        self.resyncs += 1

    def finish(self) -> TimingStats:
        """The statistics so far (NaN for no steps)."""
        late, comp = np.asarray(self._late), np.asarray(self._compute)
        empty = late.size == 0
        nan = float("nan")
        return TimingStats(
            steps=int(late.size),
            period_s=self.period_s,
            late_mean_s=nan if empty else float(late.mean()),
            late_p99_s=nan if empty else float(np.percentile(late, 99)),
            late_max_s=nan if empty else float(late.max()),
            compute_mean_s=nan if empty else float(comp.mean()),
            compute_max_s=nan if empty else float(comp.max()),
            overruns=self.overruns,
            resyncs=self.resyncs,
        )
