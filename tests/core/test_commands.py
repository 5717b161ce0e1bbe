"""Commands made in blocks (GeneratedCommands) are the CommandStream of the same twists."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.core.commands import CHECK_ROWS, CommandStream, GeneratedCommands
from coordtool.errors import BadConfigError


class _Array:
    """Twists held in an array, handed out as copies of rows (a TwistRows)."""

    def __init__(self, twist: np.ndarray) -> None:
        self.twist = twist
        self.asked: list[tuple[int, int]] = []

    @property
    def samples(self) -> int:
        return self.twist.shape[0]

    def rows(self, a: int, b: int) -> np.ndarray:
        self.asked.append((a, b))
        return self.twist[a:b].copy()


def _stream(samples: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    rng = np.random.default_rng(seed)
    t_s = np.cumsum(rng.uniform(0.005, 0.02, samples))
    twist = rng.normal(scale=0.1, size=(samples, 6))
    twist[rng.random(samples) < 0.3] = -0.0  # signed zeros stay signed
    return t_s, twist, float(t_s[-1] + 0.01)


def test_generated_commands_hold_what_the_stream_holds():
    t_s, twist, t_end = _stream(3000)
    whole = CommandStream(t_s, twist, t_end)
    made = GeneratedCommands(t_s, _Array(twist), t_end)
    assert (made.t_start_s, made.samples) == (whole.t_start_s, whole.samples) == (t_s[0], 3000)
    rng = np.random.default_rng(1)
    at = np.concatenate(
        [
            [t_s[0] - 1.0, t_s[0], t_s[17], t_end - 1e-9, t_end, t_end + 3.0],
            rng.uniform(t_s[0] - 0.1, t_end + 0.1, 500),
            np.sort(rng.uniform(t_s[100], t_s[400], 64)),  # a block of the loop's
            np.empty(0),
        ]
    )
    for times in (at, at[6:], at[:1], at[:0], np.sort(at)):
        got, want = made.sample(times), whole.sample(times)
        assert got.shape == want.shape == (times.size, 6)
        np.testing.assert_array_equal(got, want)
        assert np.signbit(got).tolist() == np.signbit(want).tolist()
    for a, b in ((0, 3000), (5, 6), (2999, 3001), (40, 40)):
        np.testing.assert_array_equal(made.rows(a, b), whole.rows(a, b))
    # past either end, or backwards: both clip a and b to 0..N (the samples' own slice)
    for a, b in ((3001, 3002), (3000, 3005), (-4, 2), (-4, -1), (7, 3), (-2, 3002)):
        lo = min(max(a, 0), 3000)
        want = twist[lo : min(max(b, lo), 3000)]
        got, held = made.rows(a, b), whole.rows(a, b)
        assert got.shape == held.shape == want.shape, (a, b)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(held, want)
    np.testing.assert_array_equal(made.twist, twist)


def test_sampling_asks_only_for_the_rows_it_holds():
    t_s, twist, t_end = _stream(3000)
    rows = _Array(twist)
    made = GeneratedCommands(t_s, rows, t_end)
    rows.asked.clear()
    made.sample(np.linspace(t_s[1000], t_s[1100], 40))
    assert rows.asked == [(1000, 1101)]


def test_generated_commands_are_checked_in_blocks_as_a_stream_is():
    t_s, twist, t_end = _stream(2 * CHECK_ROWS + 10)
    rows = _Array(twist)
    GeneratedCommands(t_s, rows, t_end)
    assert max(b - a for a, b in rows.asked) == CHECK_ROWS
    cases = {
        "big": (CHECK_ROWS + 3, 2e3, r"the twist at t = .* reaches 2e\+03; expected at most 1000"),
        "nan": (2 * CHECK_ROWS + 1, np.nan, "times and twists must be finite"),
    }
    for i, value, message in cases.values():
        bad = twist.copy()
        bad[i, 4] = value
        with pytest.raises(BadConfigError, match=message) as stream_error:
            CommandStream(t_s, bad, t_end)
        with pytest.raises(BadConfigError) as made_error:
            GeneratedCommands(t_s, _Array(bad), t_end)
        assert str(made_error.value) == str(stream_error.value)
        if value > 0:  # the time of the sample in the second block, not of the block's row
            assert f"t = {t_s[i]:.3f} s" in str(made_error.value)


@pytest.mark.parametrize(
    ("t_s", "samples", "t_end", "message"),
    [
        (
            np.arange(5.0),
            4,
            9.0,
            r"expected \(N,\) times and \(N, 6\) twists .* got \(5,\) and \(4, 6\)",
        ),
        (np.array([0.0, 2.0, 1.0]), 3, 9.0, "times must increase"),
        (np.arange(3.0), 3, 2.0, "end before t_end_s"),
    ],
)
def test_bad_generated_commands_are_refused(t_s, samples, t_end, message):
    with pytest.raises(BadConfigError, match=message):
        GeneratedCommands(t_s, _Array(np.zeros((samples, 6))), t_end)
