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
    "column_limits",
    "first_backwards",
    "first_bad_quaternion",
    "first_beyond",
    "first_nonfinite",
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


def first_bad_quaternion(norms: np.ndarray) -> int | None:
    """Index of the first norm (unit_quaternion's) off 1 by more than the tolerance, or None."""
    bad = np.flatnonzero(~(np.abs(norms - 1.0) <= QUATERNION_TOLERANCE))
    return int(bad[0]) if bad.size else None


def quaternion_error(source: Path, topic: str, i: int | str, norm: float) -> BadLogError:
    """The error of sample i (or of what the string names), whose quaternion had the norm given."""
    what = "is all zero" if norm == 0 else f"has norm {norm:.6g}"
    where = f"sample {i}" if isinstance(i, int) else i
    return BadLogError(
        f"{source}: {topic}: {where}: the orientation quaternion {what}; expected a "
        f"unit quaternion (norm within {QUATERNION_TOLERANCE:g} of 1)"
    )


def check_quaternions(source: Path, topic: str, norms: np.ndarray) -> None:
    """Raise BadLogError at the first sample whose quaternion was not a unit one.

    Args:
        source, topic: named in the error.
        norms: (N,) the norm each sample's quaternion had (unit_quaternion).
    """
    i = first_bad_quaternion(norms)
    if i is not None:
        raise quaternion_error(source, topic, i, float(norms[i]))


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
        raise negative_stamp_error(source, topic, i, int(t_ns[i]), hint)


def negative_stamp_error(source: Path, topic: str, i: int, t_ns: int, hint: str) -> BadLogError:
    """The error of sample i, whose header stamp t_ns is negative."""
    return BadLogError(
        f"{source}: {topic}: sample {i} has a negative header stamp "
        f"({t_ns / 1e9:.9f} s); expected a time >= 0 (try {hint})"
    )


def check_times(source: Path, topic: str, t_ns: np.ndarray, hint: str = _LOG_TIMES) -> None:
    """Raise BadLogError at the first sample whose time is before the previous one.

    Args:
        source: the log, named in the error.
        topic: the topic, named in the error.
        t_ns: (N,) sample times [ns].
        hint: how the caller chooses log times instead (TopicTime.log_choice).
    """
    i = first_backwards(t_ns)
    if i is not None:
        raise backwards_error(source, topic, i, int(t_ns[i]), int(t_ns[i - 1]), hint)


def first_backwards(t_ns: np.ndarray) -> int | None:
    """Index of the first time (N,) before the one before it, or None."""
    back = np.flatnonzero(np.diff(t_ns) < 0)
    return int(back[0]) + 1 if back.size else None


def backwards_error(
    source: Path, topic: str, i: int, t_ns: int, before_ns: int, hint: str
) -> BadLogError:
    """The error of sample i, whose time t_ns is before the sample before's, before_ns."""
    return BadLogError(
        f"{source}: {topic}: time goes backwards at sample {i} "
        f"({t_ns / 1e9:.9f} s after {before_ns / 1e9:.9f} s); "
        f"expected non-decreasing stamps (try {hint})"
    )


def first_nonfinite(
    values: np.ndarray, allow_nan: np.ndarray | None = None
) -> tuple[int, int] | None:
    """(row, column) of the first NaN or infinite value (row-major) not allowed, or None."""
    bad = ~np.isfinite(values)
    if allow_nan is not None:
        bad &= ~(allow_nan & np.isnan(values))
    return _first(bad)


def first_beyond(values: np.ndarray, bound: float | Sequence[float]) -> tuple[int, int] | None:
    """(row, column) of the first value (row-major) beyond its column's bound, or None."""
    return _first(np.abs(values) > column_limits(values, bound))


def _first(mask: np.ndarray) -> tuple[int, int] | None:
    """(row, column) of the first True of a (N, k) mask (row-major), or None."""
    if not mask.any():
        return None
    i, j = (int(v) for v in np.argwhere(mask)[0])
    return i, j


def column_limits(values: np.ndarray, bound: float | Sequence[float]) -> np.ndarray:
    """(k,) the bound of each column of values (N, k): one for all, or one per column."""
    return np.broadcast_to(np.asarray(bound, dtype=float), values.shape[1:])


def nonfinite_error(source: Path, topic: str, i: int, field: str, value: float) -> BadLogError:
    """The error of sample i, whose field holds a NaN or infinite value."""
    return BadLogError(
        f"{source}: {topic}: sample {i} has {field} = {value}; expected a finite number"
    )


def beyond_error(
    source: Path, topic: str, i: int, field: str, value: float, limit: float
) -> BadLogError:
    """The error of sample i, whose field is beyond the magnitude limit."""
    return BadLogError(
        f"{source}: {topic}: sample {i} has {field} = {value:g}; "
        f"expected a magnitude of at most {limit:g} (SI units)"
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

    A NaN or infinite value anywhere is reported before a value beyond its bound.

    Args:
        source: the log, named in the error.
        topic: the topic, named in the error.
        values: (N, k) decoded samples.
        fields: (k,) field name of each column, named in the error.
        allow_nan: (N, k) bool, True where NaN stands for "not in the message" and is fine.
        bound: the largest magnitude a value may have (one per column, or one for all):
            beyond it a value is absurd (a position of 1e300 m, a twist of 1e12 m/s).
    """
    bad = first_nonfinite(values, allow_nan)
    if bad is None and bound is not None:
        big = first_beyond(values, bound)
        if big is not None:
            i, j = big
            limit = float(column_limits(values, bound)[j])
            raise beyond_error(source, topic, i, fields[j], float(values[i, j]), limit)
    if bad is not None:
        i, j = bad
        raise nonfinite_error(source, topic, i, fields[j], values[i, j])
