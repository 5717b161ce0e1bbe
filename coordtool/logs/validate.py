"""Checks on decoded samples: finite values, times that never go backwards."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from coordtool.errors import BadLogError

__all__ = ["check_finite", "check_times"]


def check_times(source: Path, topic: str, t_ns: np.ndarray) -> None:
    """Raise BadLogError at the first sample whose time is before the previous one.

    Args:
        source: the log, named in the error.
        topic: the topic, named in the error.
        t_ns: (N,) sample times [ns].
    """
    back = np.flatnonzero(np.diff(t_ns) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise BadLogError(
            f"{source}: {topic}: time goes backwards at sample {i} "
            f"({t_ns[i] / 1e9:.9f} s after {t_ns[i - 1] / 1e9:.9f} s); "
            "expected non-decreasing stamps (try --time log)"
        )


def check_finite(
    source: Path,
    topic: str,
    values: np.ndarray,
    fields: Sequence[str],
    allow_nan: np.ndarray | None = None,
) -> None:
    """Raise BadLogError at the first NaN or infinite value.

    Args:
        source: the log, named in the error.
        topic: the topic, named in the error.
        values: (N, k) decoded samples.
        fields: (k,) field name of each column, named in the error.
        allow_nan: (N, k) bool, True where NaN stands for "not in the message" and is fine.
    """
    bad = ~np.isfinite(values)
    if allow_nan is not None:
        bad &= ~(allow_nan & np.isnan(values))
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise BadLogError(
            f"{source}: {topic}: sample {i} has {fields[j]} = {values[i, j]}; "
            "expected a finite number"
        )
