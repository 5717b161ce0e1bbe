"""Min/max-envelope decimation: fewer points to draw, every bucket's extremes kept."""

from __future__ import annotations

import numpy as np

__all__ = ["bucket_edges", "extrema_indices", "minmax_decimate", "path_decimate"]


def bucket_edges(n: int, buckets: int) -> np.ndarray:
    """Index boundaries splitting ``n`` samples into ``buckets`` contiguous buckets.

    Args:
        n: number of samples.
        buckets: number of buckets (at least 1).

    Returns:
        (buckets + 1,) increasing integers from 0 to n; bucket i is [edges[i], edges[i+1]).
    """
    buckets = max(1, min(buckets, n))
    return np.linspace(0, n, buckets + 1).round().astype(np.int64)


def extrema_indices(values: np.ndarray, buckets: int) -> np.ndarray:
    """Sorted indices of the minimum and maximum of every bucket, ignoring NaN.

    Args:
        values: (N,) samples.
        buckets: number of contiguous buckets to split them into.

    Returns:
        Sorted unique indices into ``values``; a bucket holding only NaN contributes its
        first index, so gaps stay gaps.
    """
    n = values.size
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    edges = bucket_edges(n, buckets)
    starts = edges[:-1]
    width = int(np.max(np.diff(edges)))
    # Gather every bucket into a padded (buckets, width) block of indices.
    offsets = np.arange(width)
    idx = starts[:, None] + offsets[None, :]
    valid = idx < edges[1:, None]
    idx = np.where(valid, idx, starts[:, None])
    block = values[idx]
    finite = valid & ~np.isnan(block)
    lo = np.argmin(np.where(finite, block, np.inf), axis=1)
    hi = np.argmax(np.where(finite, block, -np.inf), axis=1)
    rows = np.arange(starts.size)
    chosen = np.concatenate([idx[rows, lo], idx[rows, hi], [0, n - 1]])
    return np.unique(chosen)


def minmax_decimate(t: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Decimate a time series for drawing, keeping each bucket's minimum and maximum.

    The line through the returned points passes through every local extreme at the
    scale of a bucket, so peaks stay visible however long the run.

    Args:
        t: (N,) sample times.
        y: (N,) values (NaN allowed).
        max_points: upper bound on the number of points returned (at least 4).

    Returns:
        (t_out, y_out), a subsequence of the input in time order; the input itself when
        it already has at most ``max_points`` samples.
    """
    if y.size <= max_points:
        return t, y
    keep = extrema_indices(y, max(1, (max_points - 2) // 2))
    return t[keep], y[keep]


def path_decimate(x: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Decimate a planar path, keeping each bucket's extreme x and y points.

    Args:
        x: (N,) x coordinates.
        y: (N,) y coordinates.
        max_points: upper bound on the number of points returned (at least 6).

    Returns:
        (x_out, y_out), a subsequence of the path in order; the path's bounding box is kept.
    """
    if x.size <= max_points:
        return x, y
    buckets = max(1, (max_points - 2) // 4)
    keep = np.union1d(extrema_indices(x, buckets), extrema_indices(y, buckets))
    return x[keep], y[keep]
