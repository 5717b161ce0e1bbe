"""unwrap_continued: np.unwrap of a series window by window, each window from the one before."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.logs.unwrap import unwrap_continued


@pytest.mark.parametrize("cuts", [(1, 2, 7, 40), (63,), (3, 4, 5, 6, 7, 8, 9, 10)])
def test_windows_from_the_sample_before_give_numpys_numbers(cuts: tuple[int, ...]) -> None:
    rng = np.random.default_rng(sum(cuts))
    theta = np.mod(np.cumsum(rng.normal(0.0, 2.5, 64)) + np.pi, 2 * np.pi) - np.pi
    theta[20] = theta[19] + np.pi  # a difference of exactly pi, either way
    theta[30] = theta[29] - np.pi
    whole = np.unwrap(theta)
    out, total = unwrap_continued(theta[: cuts[0] + 1])
    parts = [out]
    a = cuts[0]  # the window's first sample is the last one of the window before
    for k in (*cuts[1:], theta.size - 1 - sum(cuts)):
        if k <= 0:
            continue
        out, total = unwrap_continued(theta[a : a + k + 1], float(total[-1]))
        assert out[0].tobytes() == parts[-1][-1].tobytes()  # the sample before, again
        parts.append(out[1:])
        a += k
    assert np.concatenate(parts).tobytes() == whole.tobytes()
