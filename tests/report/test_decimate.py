"""Min/max decimation: fewer points, yet the extremes of every bucket survive."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from coordtool.report.decimate import (
    bucket_edges,
    extrema_indices,
    minmax_decimate,
    path_decimate,
)

values = st.floats(-1e6, 1e6, allow_nan=False, width=64)
series = arrays(np.float64, st.integers(1, 3000), elements=values)


@settings(max_examples=150, deadline=None)
@given(y=series, max_points=st.integers(4, 400))
def test_every_bucket_keeps_its_max_and_min(y, max_points):
    t = np.arange(y.size, dtype=float)
    td, yd = minmax_decimate(t, y, max_points)
    if y.size <= max_points:
        assert np.array_equal(yd, y)
        return
    assert yd.size <= max_points
    assert np.all(np.diff(td) > 0), "a subsequence in time order"
    assert np.array_equal(yd, y[td.astype(int)]), "only original samples"
    edges = bucket_edges(y.size, (max_points - 2) // 2)
    for lo, hi in itertools.pairwise(edges):
        inside = yd[(td >= lo) & (td < hi)]
        assert y[lo:hi].max() in inside
        assert y[lo:hi].min() in inside


@settings(max_examples=60, deadline=None)
@given(y=series, buckets=st.integers(1, 200))
def test_extrema_indices_hold_global_extremes(y, buckets):
    keep = extrema_indices(y, buckets)
    assert np.all(np.diff(keep) > 0)
    assert y[keep].max() == y.max() and y[keep].min() == y.min()
    assert keep[0] == 0 and keep[-1] == y.size - 1


def test_a_single_spike_in_an_hour_survives():
    rate = 100.0
    t = np.arange(0, 3600, 1 / rate)
    y = 0.01 * np.sin(t)
    y[123_456] = 0.9
    td, yd = minmax_decimate(t, y, 3000)
    assert yd.size <= 3000
    assert yd.max() == 0.9 and td[np.argmax(yd)] == t[123_456]


def test_nan_gaps_stay_gaps():
    y = np.concatenate([np.ones(500), np.full(2000, np.nan), np.ones(500) * 2])
    t = np.arange(y.size, dtype=float)
    _, yd = minmax_decimate(t, y, 100)
    assert np.isnan(yd).any()
    assert np.nanmax(yd) == 2 and np.nanmin(yd) == 1


@settings(max_examples=40, deadline=None)
@given(n=st.integers(10, 5000), seed=st.integers(0, 1000))
def test_path_keeps_its_bounding_box(n, seed):
    rng = np.random.default_rng(seed)
    x, y = np.cumsum(rng.standard_normal((2, n)), axis=1)
    xd, yd = path_decimate(x, y, 200)
    assert xd.size == yd.size <= 200
    assert (xd.min(), xd.max(), yd.min(), yd.max()) == (x.min(), x.max(), y.min(), y.max())
