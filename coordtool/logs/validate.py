"""Checks on decoded samples: finite values, times that never go backwards."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from coordtool.errors import BadLogError
from coordtool.logs.timing import TIME_OPTION

_LOG_TIMES = f"{TIME_OPTION} log"

__all__ = [
    "QUATERNION_TOLERANCE",
    "check_finite",
    "check_quaternions",
    "check_stamps",
    "check_times",
    "unit_quaternion",
]

# How far a quaternion's norm may be from 1 and still be a rotation (normalised); beyond
# it the log is refused: a scaled or zero quaternion is a bug of the recorder, not noise.
QUATERNION_TOLERANCE = 1e-3


def unit_quaternion(
    x: float, y: float, z: float, w: float
) -> tuple[float, float, float, float, float]:
    """(x, y, z, w) normalised, and the norm it had (NaN for a zero or non-finite one).

    The norm is kept beside each sample and checked by check_quaternions once the topic
    is read, so that a bad optional topic can be set aside with a note.
    """
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (norm > 0 and math.isfinite(norm)):
        return 0.0, 0.0, 0.0, 1.0, math.nan if norm != 0 else 0.0
    return x / norm, y / norm, z / norm, w / norm, norm


def check_quaternions(source: Path, topic: str, norms: np.ndarray) -> None:
    """Raise BadLogError at the first sample whose quaternion was not a unit one.

    Args:
        source, topic: named in the error.
        norms: (N,) the norm each sample's quaternion had (unit_quaternion).
    """
    bad = np.flatnonzero(~(np.abs(norms - 1.0) <= QUATERNION_TOLERANCE))
    if bad.size:
        i = int(bad[0])
        what = "is all zero" if norms[i] == 0 else f"has norm {norms[i]:.6g}"
        raise BadLogError(
            f"{source}: {topic}: sample {i}: the orientation quaternion {what}; expected a "
            f"unit quaternion (norm within {QUATERNION_TOLERANCE:g} of 1)"
        )


def check_stamps(source: Path, topic: str, t_ns: np.ndarray, hint: str = _LOG_TIMES) -> None:
    """Raise BadLogError at the first negative header stamp (a time before 1970).

    Args:
        source, topic: named in the error.
        t_ns: (N,) header stamps [ns] as recorded (0 where unset).
        hint: how the caller chooses log times instead (TopicTime.log_choice).
    """
    neg = np.flatnonzero(t_ns < 0)
    if neg.size:
        i = int(neg[0])
        raise BadLogError(
            f"{source}: {topic}: sample {i} has a negative header stamp "
            f"({t_ns[i] / 1e9:.9f} s); expected a time >= 0 (try {hint})"
        )


def check_times(source: Path, topic: str, t_ns: np.ndarray, hint: str = _LOG_TIMES) -> None:
    """Raise BadLogError at the first sample whose time is before the previous one.

    Args:
        source: the log, named in the error.
        topic: the topic, named in the error.
        t_ns: (N,) sample times [ns].
        hint: how the caller chooses log times instead (TopicTime.log_choice).
    """
    back = np.flatnonzero(np.diff(t_ns) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise BadLogError(
            f"{source}: {topic}: time goes backwards at sample {i} "
            f"({t_ns[i] / 1e9:.9f} s after {t_ns[i - 1] / 1e9:.9f} s); "
            f"expected non-decreasing stamps (try {hint})"
        )


def check_finite(
    source: Path,
    topic: str,
    values: np.ndarray,
    fields: Sequence[str],
    allow_nan: np.ndarray | None = None,
    bound: float | Sequence[float] | None = None,
) -> None:
    """Raise BadLogError at the first NaN or infinite value, or one beyond its bound.

    Args:
        source: the log, named in the error.
        topic: the topic, named in the error.
        values: (N, k) decoded samples.
        fields: (k,) field name of each column, named in the error.
        allow_nan: (N, k) bool, True where NaN stands for "not in the message" and is fine.
        bound: the largest magnitude a value may have (one per column, or one for all):
            beyond it a value is absurd (a position of 1e300 m, a twist of 1e12 m/s).
    """
    bad = ~np.isfinite(values)
    if allow_nan is not None:
        bad &= ~(allow_nan & np.isnan(values))
    if bound is not None and not bad.any():
        limit = np.broadcast_to(np.asarray(bound, dtype=float), values.shape[1:])
        big = np.abs(values) > limit
        if big.any():
            i, j = (int(v) for v in np.argwhere(big)[0])
            raise BadLogError(
                f"{source}: {topic}: sample {i} has {fields[j]} = {values[i, j]:g}; "
                f"expected a magnitude of at most {limit[j]:g} (SI units)"
            )
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise BadLogError(
            f"{source}: {topic}: sample {i} has {fields[j]} = {values[i, j]}; "
            "expected a finite number"
        )
