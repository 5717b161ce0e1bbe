"""The hand's lag: the compiled loop against the same loop in numpy, tolerance 0."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core import hand
from coordtool.core.hand import HandTwists


def _whole(starts, targets, samples, smooth, dt, bands, deadband):
    """The compiled hand's rows of every sample, in one call."""
    starts, targets = np.asarray(starts), np.asarray(targets, dtype=float)
    return HandTwists(starts, targets, samples, smooth, dt, bands, deadband).rows(0, samples)


def _numpy_hand(starts, targets, samples, smooth, dt, bands, deadband):
    out = np.empty((samples, 6))
    twist, acc = np.zeros(6), [0.0, 0.0, 0.0]
    bounds = [*starts[1:], samples]
    for m, (a, b) in enumerate(zip(starts, bounds, strict=True)):
        target = targets[m].copy()
        for i in range(a, b):
            for k in range(3):
                if abs(acc[k]) > bands[k] and np.sign(target[2 + k]) == np.sign(acc[k]):
                    target[2 + k] = -target[2 + k]
            twist = twist + (target - twist) * smooth
            if not target.any() and np.linalg.norm(twist) < deadband:
                twist = np.zeros(6)
            out[i] = twist
            for k in range(3):
                acc[k] += twist[2 + k] * dt
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_hand_is_the_numpy_loops(seed):
    rng = np.random.default_rng(seed)
    samples = 3000
    starts = np.concatenate([[0], np.sort(rng.choice(np.arange(1, samples), 40, replace=False))])
    targets = rng.normal(scale=0.2, size=(starts.size, 6))
    targets[rng.random(starts.size) < 0.4] = 0.0  # holds
    targets[:, 1] *= rng.random(starts.size) < 0.5  # some zero components
    args = (starts, targets, samples, 0.1, 0.01, (0.02, 0.05, 0.05), 1e-3)
    np.testing.assert_array_equal(_whole(*args), _numpy_hand(*args))


def test_one_segment_of_no_sample_to_the_end():
    out = _whole(np.array([0, 5, 5]), np.ones((3, 6)), 5, 0.5, 0.01, (1, 1, 1), 1e-4)
    np.testing.assert_array_equal(
        out, _numpy_hand([0, 5, 5], np.ones((3, 6)), 5, 0.5, 0.01, (1, 1, 1), 1e-4)
    )


@pytest.mark.parametrize("starts", [[1, 4], [0, 4, 2], [0, 9]])
def test_bad_starts_are_refused(starts):
    with pytest.raises(ValueError, match="starts"):
        _whole(np.array(starts), np.ones((len(starts), 6)), 5, 0.5, 0.01, (1, 1, 1), 1e-4)


def test_samples_without_a_segment_are_refused():
    with pytest.raises(ValueError, match="no segment for 5 samples"):
        _whole(np.array([], dtype=np.int64), np.ones((0, 6)), 5, 0.5, 0.01, (1, 1, 1), 0)


def _hand_args(seed: int, samples: int):
    rng = np.random.default_rng(seed)
    starts = np.concatenate([[0], np.sort(rng.choice(np.arange(1, samples), 60, replace=False))])
    starts[5] = starts[6]  # a segment of no sample inside the run
    targets = rng.normal(scale=0.2, size=(starts.size, 6))
    targets[rng.random(starts.size) < 0.4] = 0.0
    return (starts, targets, samples, 0.1, 0.01, (0.02, 0.05, 0.05), 1e-3)


def _asked(n: int, every: int) -> list[tuple[int, int]]:
    """Ranges in the orders the callers ask: jumps, repeats, blocks in order from the
    start, from mid-run and past a mark, two callers' blocks interleaved, the last row."""
    jumps = [(0, n), (0, 1), (6, 8), (7, 7), (700, n - 900), (n - 1, n), (1234, 1234 + 2)]
    jumps += [(5, 9), (5, 9), (every - 1, every + 1), (every, every + 3), (n - 3, n)]
    in_order = [(a, min(a + 512, n)) for a in range(0, n, 512)]
    from_mid = [(a, min(a + 97, n)) for a in range(every + 11, n, 97)]
    pairs = [(a, min(a + 300, n)) for a in range(0, n, 300)]
    interleaved = [r for a, b in pairs for r in ((a, b), (max(a - 1, 0), b))]
    return [(a, b) for a, b in jumps + in_order + from_mid + interleaved + jumps if b <= n]


@pytest.mark.parametrize(
    ("every", "samples"),
    [(7, 3000), (256, 3000), (256, 2048), (hand.MARK_EVERY, 3000),
     (hand.MARK_EVERY, 2 * hand.MARK_EVERY + 1000), (hand.MARK_EVERY, 3 * hand.MARK_EVERY)],
)  # fmt: skip
def test_the_hand_made_in_blocks_is_the_whole_hand(every, samples, monkeypatch):
    """Rows from any sample, in any order, across the kept states (and with the samples
    ending on a mark), are the whole run's, tolerance 0."""
    monkeypatch.setattr(hand, "MARK_EVERY", every)
    args = _hand_args(every + samples, samples)
    whole = _numpy_hand(*args)
    blocks = hand.HandTwists(*args)
    assert blocks.samples == samples
    for a, b in _asked(samples, every):
        got = blocks.rows(a, b)
        np.testing.assert_array_equal(got, whole[a:b], err_msg=f"{a}..{b}")
        assert np.signbit(got).tolist() == np.signbit(whole[a:b]).tolist()


@pytest.mark.parametrize("rows", [(-1, 3), (2, 1), (0, 3001)])
def test_rows_beyond_the_hand_are_refused(rows):
    with pytest.raises(ValueError, match=r"HandTwists.rows: samples .* of 3000"):
        hand.HandTwists(*_hand_args(0, 3000)).rows(*rows)
