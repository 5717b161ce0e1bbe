"""/tf's published steps: the rule of logs.tf_packer.published_steps, counted step by step."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.logs.tf_packer import published_steps


def _kept(t_s: np.ndarray, rate_hz: float) -> list[int]:
    """The rule in seconds, one step at a time: the first, each 1 / rate on, the last (unless
    at the time of the last kept: a repeated stamp).

    Within 10 ns, the writer's tolerance against the step clock's rounding.
    """
    kept = [0]
    for i in range(1, t_s.size):
        if t_s[i] - t_s[kept[-1]] >= 1 / rate_hz - 1e-8:
            kept.append(i)
    last = t_s.size - 1
    return kept if kept[-1] == last or t_s[last] == t_s[kept[-1]] else [*kept, last]


def _steps(t_s: np.ndarray, rate_hz: float, block: int = 16_384) -> list[int]:
    steps, t_ns = published_steps(t_s, rate_hz, 7, block)
    assert t_ns.tolist() == (7 + np.round(t_s[steps] * 1e9).astype(np.int64)).tolist()
    return steps.tolist()


@pytest.mark.parametrize("steps", [1, 2, 3, 5, 6, 200, 1001])
def test_20_hz_of_a_100_hz_run_is_every_fifth_step_and_the_last(steps: int) -> None:
    t_s = np.cumsum(np.full(steps, 0.01)) - 0.01  # float rounding: 0.01 is not exact
    expected = sorted({*range(0, steps, 5), steps - 1})
    assert len(expected) == len(range(0, steps, 5)) + ((steps - 1) % 5 != 0)
    for block in (1, 3, 5, 64, 16_384):  # the last published time carried across blocks
        assert _steps(t_s, 20.0, block) == expected


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("rate_hz", [0.5, 7.0, 20.0, 30.0, 100.0, 250.0, 1e6])
def test_uneven_times_follow_the_rule(seed: int, rate_hz: float) -> None:
    rng = np.random.default_rng(seed)
    t_s = np.cumsum(rng.choice([0.0, 0.004, 0.01, 0.01, 0.013], size=300))  # repeats too
    t_s = np.round(t_s * 1e9) / 1e9  # on the ns grid, as the rule in seconds sees them
    for block in (7, 16_384):
        assert _steps(t_s, rate_hz, block) == _kept(t_s, rate_hz)


def test_a_rate_at_or_above_the_control_rate_gives_every_step() -> None:
    t_s = np.arange(50) / 100
    for rate_hz in (100.0, 100.0 + 1e-9, 150.0, 1e9):
        assert _steps(t_s, rate_hz) == list(range(50))
    assert _steps(t_s, 99.0) == [0, *range(2, 50, 2), 49]
    assert _steps(t_s, 1e-12) == [0, 49]  # a period past the run
    assert _steps(t_s, 1e-30, block=4) == [0, 49]  # a period past int64's ns
    assert _steps(t_s, 1e-300) == _steps(t_s, 5e-324) == [0, 49]  # past a float's range
    assert _steps(t_s[:0], 20.0) == []


def test_the_last_step_at_the_last_published_time_is_not_published_again() -> None:
    t_s = np.array([0.0, 0.05, 0.05])
    assert _steps(t_s, 20.0) == [0, 1]  # tf2 would drop a repeated stamp
    assert _steps(np.array([0.0, 0.05, 0.05, 0.06]), 20.0) == [0, 1, 3]


@pytest.mark.parametrize("rate_hz", [0.0, -1.0, float("nan"), float("inf")])
def test_a_bad_rate_is_refused(rate_hz: float) -> None:
    with pytest.raises(ValueError, match="tf rate"):
        published_steps(np.arange(5.0), rate_hz)
