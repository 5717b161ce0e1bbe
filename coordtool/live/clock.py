"""The pace of a live session: a clock that tells the time and sleeps until a deadline."""

from __future__ import annotations

import time
from typing import Protocol

__all__ = ["Clock", "MonotonicClock"]


class Clock(Protocol):
    """Time source of a real-time loop; tests may substitute one that runs faster."""

    def now_s(self) -> float:
        """Seconds on a monotonic scale (the origin is arbitrary)."""
        ...

    def sleep_until(self, t_s: float) -> None:
        """Return at time t_s (at once if it has passed)."""
        ...


class MonotonicClock:
    """Real time: time.perf_counter and time.sleep (clock_nanosleep on Linux)."""

    def now_s(self) -> float:
        """Seconds of perf_counter."""
        return time.perf_counter()

    def sleep_until(self, t_s: float) -> None:
        """Sleep until t_s; returns at once if it has passed."""
        remaining = t_s - time.perf_counter()
        if remaining > 0:
            time.sleep(remaining)
