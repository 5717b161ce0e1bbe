"""The spaceball operator: the compiled hand gives the Python sample loop's commands exactly."""

from __future__ import annotations

import math
import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from coordtool.scenarios import SpaceballCommands, generate


def _python_spaceball(spec: SpaceballCommands, duration_s: float, rate_hz: float, seed: int):
    """The generator as it was: one Python iteration per sample (the reference)."""
    rng = np.random.default_rng(seed)
    t = np.arange(max(1, math.ceil(duration_s * rate_hz - 1e-9))) / rate_hz
    dt = 1.0 / rate_hz
    out = np.zeros((t.size, 6))
    smooth = 1.0 - math.exp(-dt / spec.hand_tau_s)
    target = np.zeros(6)
    seg_end = 0.0
    first = True
    z = tilt_x = tilt_y = 0.0
    twist = np.zeros(6)
    for i, ti in enumerate(t):
        if ti >= seg_end:
            seg_end = ti + rng.uniform(*spec.segment_s)
            if not first and rng.random() < spec.hold_probability:
                target = np.zeros(6)
            else:
                direction = rng.normal(size=3) * (1.0, 1.0, 0.4)
                direction /= np.linalg.norm(direction)
                target = np.empty(6)
                target[:3] = direction * spec.max_speed_mps * rng.uniform(0.25, 1.0)
                target[3:5] = rng.uniform(-1, 1, 2) * spec.max_rate_rad_s / 3.0
                target[5] = rng.uniform(-1, 1) * spec.max_rate_rad_s
            first = False
        for idx, value, band in (
            (2, z, spec.max_z_m),
            (3, tilt_x, spec.max_tilt_rad),
            (4, tilt_y, spec.max_tilt_rad),
        ):
            if abs(value) > band and np.sign(target[idx]) == np.sign(value):
                target[idx] = -target[idx]
        twist = twist + (target - twist) * smooth
        if not target.any() and np.linalg.norm(twist) < spec.deadband:
            twist = np.zeros(6)
        out[i] = twist
        z += twist[2] * dt
        tilt_x += twist[3] * dt
        tilt_y += twist[4] * dt
    return t, out


SPECS = {
    "default": SpaceballCommands(),
    # tight bands: the targets turn back often; many holds: the deadband zeroes often
    "bands and holds": SpaceballCommands(max_z_m=0.01, max_tilt_rad=0.02, hold_probability=0.8),
    "short segments": SpaceballCommands(segment_s=(0.005, 0.03), deadband=1e-2),
    "one segment": SpaceballCommands(segment_s=(100.0, 100.0)),
}


@pytest.mark.parametrize("name", sorted(SPECS))
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_the_commands_are_the_python_loops_bit_for_bit(name, seed):
    spec = SPECS[name]
    for duration_s, rate_hz in ((60.0, 100.0), (7.3, 333.0)):
        want_t, want = _python_spaceball(spec, duration_s, rate_hz, seed)
        got = generate(spec, duration_s, rate_hz, seed)
        np.testing.assert_array_equal(got.t_s, want_t)
        np.testing.assert_array_equal(got.twist, want)  # tolerance 0
        assert np.signbit(got.twist).tolist() == np.signbit(want).tolist()  # zeros too
        assert got.t_end_s == duration_s


def test_segments_below_the_times_rounding_start_one_a_sample():
    """t + a 1e-20 s segment is t itself past the first sample: each sample starts one."""
    spec = SpaceballCommands(segment_s=(1e-20, 1e-20), hold_probability=0.5)
    want_t, want = _python_spaceball(spec, 2.0, 100.0, 4)
    got = generate(spec, 2.0, 100.0, 4)
    np.testing.assert_array_equal(got.t_s, want_t)
    np.testing.assert_array_equal(got.twist, want)


def test_a_session_shorter_than_a_sample_has_one():
    got = generate(SpaceballCommands(), 0.001, 100.0, 0)
    assert got.twist.shape == (1, 6)
    np.testing.assert_array_equal(
        got.twist, _python_spaceball(SpaceballCommands(), 0.001, 100, 0)[1]
    )


def test_the_deadband_is_decided_as_numpys_norm_decides():
    """A deadband at a twist's norm (to the last bit) zeroes where the Python loop does."""
    spec = replace(SpaceballCommands(), hold_probability=0.9)
    _, ref = _python_spaceball(spec, 30.0, 100.0, 3)
    norms = np.linalg.norm(ref, axis=1)
    for deadband in norms[(norms > 0) & (norms < 1e-2)][::50][:5]:
        tight = replace(spec, deadband=float(deadband))
        np.testing.assert_array_equal(
            generate(tight, 30.0, 100.0, 3).twist, _python_spaceball(tight, 30.0, 100.0, 3)[1]
        )


def test_the_spaceball_twists_are_not_held_whole():
    """An hour's twists held whole were 17 MiB; made block by block, the times are held."""
    tracemalloc.start()
    try:
        commands = generate(SpaceballCommands(), 600.0, 100.0, 0)
        held, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert commands.samples == 60_000
    assert held < 12 * commands.samples  # the times alone are 8 bytes a sample, twists 48
