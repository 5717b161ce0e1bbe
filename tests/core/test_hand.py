"""The hand's lag: the compiled loop against the same loop in numpy, tolerance 0."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.hand import lagged_twists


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
    np.testing.assert_array_equal(lagged_twists(*args), _numpy_hand(*args))


def test_one_segment_of_no_sample_to_the_end():
    out = lagged_twists(np.array([0, 5, 5]), np.ones((3, 6)), 5, 0.5, 0.01, (1, 1, 1), 1e-4)
    np.testing.assert_array_equal(
        out, _numpy_hand([0, 5, 5], np.ones((3, 6)), 5, 0.5, 0.01, (1, 1, 1), 1e-4)
    )


@pytest.mark.parametrize("starts", [[1, 4], [0, 4, 2], [0, 9]])
def test_bad_starts_are_refused(starts):
    with pytest.raises(ValueError, match="starts"):
        lagged_twists(np.array(starts), np.ones((len(starts), 6)), 5, 0.5, 0.01, (1, 1, 1), 1e-4)


def test_samples_without_a_segment_are_refused():
    with pytest.raises(ValueError, match="no segment for 5 samples"):
        lagged_twists(np.array([], dtype=np.int64), np.ones((0, 6)), 5, 0.5, 0.01, (1, 1, 1), 0)
