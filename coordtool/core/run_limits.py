"""The largest run coordtool accepts, and the largest magnitudes its inputs may hold."""

from __future__ import annotations

import math

from coordtool.errors import BadConfigError

__all__ = [
    "MAX_DURATION_S",
    "MAX_POSITION",
    "MAX_RATE_HZ",
    "MAX_SPEED",
    "MAX_STEPS",
    "check_run_size",
]

# simulate and replay stream their rows to the outputs, which grow with every step
# (log.mcap: about 130 kB per second of session at 100 Hz, two controllers); record holds
# every step in memory until it writes. An hour is the longest session tested.
MAX_DURATION_S = 3600.0  # one hour of operator session
MAX_RATE_HZ = 10_000.0  # well above any control loop of a mobile manipulator
MAX_STEPS = 2_000_000  # steps of a controller: e.g. 3600 s at 500 Hz, 200 s at 10 kHz

# Magnitudes beyond these are absurd, not data (SI units): no robot log, start pose or
# operator moves so (logs/ and the [initial] tables refuse them), and the closed loop's
# arithmetic is not safe far beyond them.
MAX_SPEED = 1e3
"""The largest magnitude of a velocity component [m/s or rad/s] an input may hold: a
logged twist, joint, wheel or base velocity (logs/), and every component of the
operator's commanded twist, whatever its source (core/commands.py: a scenario's
generator, a log's twists times the replay's scale)."""
MAX_POSITION = 1e8
"""The largest magnitude of a position [m] (UTM coordinates are ~1e7) or joint angle [rad]."""


def check_run_size(duration_s: float, rate_hz: float, where: str) -> None:
    """Refuse a run longer, faster or with more steps than the limits above.

    Args:
        duration_s: the operator's session [s] (the command window; the tail comes on top).
        rate_hz: the control rate [Hz].
        where: what named the values, for the message (a flag, a file and key).

    Raises:
        BadConfigError: one line naming the value, the limit and its reason (memory).
    """
    if not (math.isfinite(duration_s) and 0 < duration_s <= MAX_DURATION_S):
        raise BadConfigError(
            f"{where}: duration {duration_s:g} s: expected a positive number of seconds, at "
            f"most {MAX_DURATION_S:g} (the outputs grow with every step)"
        )
    if not (math.isfinite(rate_hz) and 0 < rate_hz <= MAX_RATE_HZ):
        raise BadConfigError(
            f"{where}: rate {rate_hz:g} Hz: expected a positive number of Hz, at most "
            f"{MAX_RATE_HZ:g} (the outputs grow with every step)"
        )
    steps = duration_s * rate_hz
    if steps > MAX_STEPS:
        raise BadConfigError(
            f"{where}: {duration_s:g} s at {rate_hz:g} Hz is {steps:.3g} steps; expected at "
            f"most {MAX_STEPS:g} (the outputs grow with every step): shorten it or lower the rate"
        )
