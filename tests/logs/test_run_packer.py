"""RunPacker's compiled packing: numpy's bytes (tests/logs/run_oracle.py), window by window."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.errors import BadResultError
from coordtool.logs.run_packer import RunPacker, RunRows
from coordtool.logs.run_topics import CONTROLLER_TOPICS, controller_topic
from coordtool.logs.step_records import StepRecords
from tests.logs.run_oracle import NumpyRunPacker

CONTROLLER = "perceptive"
CHANNELS = {
    controller_topic(CONTROLLER, leaf): 3 + i for i, (leaf, _) in enumerate(CONTROLLER_TOPICS)
}
ODD = (-0.0, np.nan, np.inf, -np.inf)


def _sprinkle(rng: np.random.Generator, a: np.ndarray, values: tuple[float, ...], p: float) -> None:
    """Set a fraction p of a's entries to values drawn from values."""
    hit = rng.random(a.shape) < p
    a[hit] = rng.choice(values, hit.sum())


def _times(rng: np.random.Generator, k: int) -> np.ndarray:
    """(k,) non-decreasing times [s] from a negative start: repeated, sub-ns and long steps."""
    dt = rng.choice(
        [0.0, 0.4e-9, 1e-3, 0.01, 0.0123456789, 2.5], k - 1, p=[0.1, 0.1, 0.3, 0.3, 0.1, 0.1]
    )
    return rng.uniform(-3.0, 3.0) + np.concatenate([[0.0], np.cumsum(dt)])


def _angles(rng: np.random.Generator, k: int) -> np.ndarray:
    """(k,) angles in [-pi, pi) [rad], wrapping often; steps of exactly +-pi and -0.0."""
    theta = np.mod(np.cumsum(rng.normal(0.0, 2.0, k)) + np.pi, 2 * np.pi) - np.pi
    jumps = rng.random(k) < 0.05
    theta[jumps] = np.roll(theta, 1)[jumps] + rng.choice([np.pi, -np.pi], jumps.sum())
    _sprinkle(rng, theta, (-0.0,), 0.05)
    at = rng.integers(0, k, 4)
    theta[at] = 0.0
    theta[np.minimum(at + 1, k - 1)] = [np.pi, -np.pi, np.pi, -np.pi]  # steps of exactly pi
    return theta


def _run(rng: np.random.Generator, k: int, n: int, *, odd_base: bool = False) -> RunRows:
    """A run of k steps and n arm joints with absent poses, odd values and awkward layouts."""
    q, u = rng.normal(size=(k, n)), rng.normal(0.0, 3.0, (k, 2 + n))
    _sprinkle(rng, q, (-0.0,), 0.05)
    _sprinkle(rng, u, (-0.0, 0.0), 0.1)
    base = np.column_stack([rng.normal(size=(k, 2)) * 10, _angles(rng, k)])
    if odd_base:
        _sprinkle(rng, base, ODD, 0.02)
    wide = rng.uniform(-10.0, 10.0, (k, 14))  # poses as strided views of a wider table
    pose, pose_ref = wide[:, 1:7], wide[:, 8:14]
    _sprinkle(rng, wide, ODD, 0.01)
    pose[rng.random(k) < 0.05] = np.nan  # absent messages
    pose_ref[: rng.integers(0, k + 1)] = np.nan  # a reference undefined before it starts
    return RunRows(CONTROLLER, _times(rng, k), pose, pose_ref, np.asfortranarray(u), base, q)


def _same(got: StepRecords, want: StepRecords) -> None:
    assert got.blob.tobytes() == want.blob.tobytes()
    for name in ("step_bytes", "t_ns", "channel_ids", "present", "offsets"):
        g, w = getattr(got, name), getattr(want, name)
        assert g.dtype == w.dtype and np.array_equal(g, w), name


def _windows(rng: np.random.Generator, k: int) -> list[tuple[int, int]]:
    """Consecutive windows covering 0..k: many of 1 step, some long."""
    cuts, a = [], 0
    while a < k:
        b = min(k, a + int(rng.choice([1, 1, 2, 3, 17, 512])))
        cuts.append((a, b))
        a = b
    return cuts


def _pack_both(robot, run: RunRows, t0_ns: int, windows: list[tuple[int, int]]) -> None:
    packer, oracle = (
        RunPacker(robot, run, CHANNELS, t0_ns),
        NumpyRunPacker(robot, run, CHANNELS, t0_ns),
    )
    for a, b in windows:
        _same(packer.pack(a, b), oracle.pack(a, b))


# log times from 0, negative ones, realistic ones, and ones whose seconds pass int32's range
@pytest.mark.parametrize("t0_ns", [0, -7_300_000_123, 1_766_000_000_123_456_789, 2**62])
@pytest.mark.parametrize("seed", range(6))
def test_random_windows_are_numpys_bytes(robot, seed: int, t0_ns: int) -> None:
    rng = np.random.default_rng(seed)
    k = int(rng.choice([1, 2, 3, 40, 700]))
    run = _run(rng, k, robot.n_joints, odd_base=seed % 3 == 0)
    _pack_both(robot, run, t0_ns, _windows(rng, k))


@pytest.mark.parametrize("k", [1, 2, 3])
def test_runs_of_few_steps_one_window_or_one_a_step(robot, k: int) -> None:
    run = _run(np.random.default_rng(k), k, robot.n_joints)
    _pack_both(robot, run, 0, [(0, k)])
    _pack_both(robot, run, 0, [(i, i + 1) for i in range(k)])


def test_all_times_equal_and_negative_zeros(robot) -> None:
    """Repeated times carry no motion; -0.0 commands and angles keep their sign as numpy's."""
    k, n = 9, robot.n_joints
    z = np.full((k, 6), -0.0)
    u = np.full((k, 2 + n), -0.0)
    run = RunRows(
        CONTROLLER, np.full(k, -1.5), z, z, u, np.full((k, 3), -0.0), np.full((k, n), -0.0)
    )
    _pack_both(robot, run, 0, [(0, 1), (1, 5), (5, 9)])


def test_decreasing_times_are_refused_as_numpy_refused_them(robot) -> None:
    run = _run(np.random.default_rng(7), 30, robot.n_joints)
    t = run.t_s.copy()
    t[20] = t[19] - 1e-6
    back = RunRows(CONTROLLER, t, run.pose, run.pose_ref, run.u, run.base, run.q)
    packer = RunPacker(robot, back, CHANNELS, 0)
    oracle = NumpyRunPacker(robot, back, CHANNELS, 0)
    _same(packer.pack(0, 10), oracle.pack(0, 10))
    for p in (packer, oracle):
        with pytest.raises(BadResultError, match="perceptive: step times decrease near step 10"):
            p.pack(10, 25)
    with pytest.raises(ValueError, match=r"window 11\.\.12 after 10 of 30 steps"):
        packer.pack(11, 12)


def _fields(packer: RunPacker, records: StepRecords) -> np.ndarray:
    """The (K,) steps of records holding every message, as the packer's layout."""
    assert records.present.all()
    return np.frombuffer(records.blob.tobytes(), dtype=packer.layout.dtype)


def test_poses_are_pinocchios_rotations(robot) -> None:
    rng = np.random.default_rng(3)
    run = _run(rng, 50, robot.n_joints)
    pose = rng.uniform(-3.2, 3.2, (50, 6))
    run = RunRows(CONTROLLER, np.arange(50) * 0.01, pose, pose, run.u, run.base, run.q)
    packer = RunPacker(robot, run, CHANNELS, 0)
    steps = _fields(packer, packer.pack(0, 50))
    for i in (2, 3):
        got = steps[f"{i}.pose"]
        np.testing.assert_array_equal(got[:, :3], pose[:, :3])
        for (x, y, z, w), rpy in zip(got[:, 3:], pose[:, 3:], strict=True):
            R = pin.Quaternion(w, x, y, z).matrix()
            np.testing.assert_allclose(R, pin.rpy.rpyToMatrix(*rpy), atol=1e-14)


def test_a_turn_across_pi_and_windows_has_one_yaw_rate(robot) -> None:
    """A base turning at 2 rad/s while driving 0.5 m/s ahead, theta wrapped into [-pi, pi)."""
    k, n, dt = 400, robot.n_joints, 0.01
    t = np.arange(k) * dt
    theta = 2.0 * t
    x, y = np.cumsum(0.5 * dt * np.cos(theta)), np.cumsum(0.5 * dt * np.sin(theta))
    wrapped = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    base = np.column_stack(
        [np.concatenate([[0.0], x[:-1]]), np.concatenate([[0.0], y[:-1]]), wrapped]
    )
    u = np.zeros((k, 2 + n))
    u[:, 0], u[:, 1] = 1.0, -2.0
    run = RunRows(CONTROLLER, t, np.zeros((k, 6)), np.zeros((k, 6)), u, base, np.zeros((k, n)))
    packer = RunPacker(robot, run, CHANNELS, 0)
    steps = np.concatenate(
        [_fields(packer, packer.pack(a, b)) for a, b in ((0, 1), (1, 150), (150, k))]
    )
    np.testing.assert_allclose(steps["1.twist"][:, 5], 2.0, rtol=1e-9)
    np.testing.assert_allclose(steps["1.twist"][:, 0], 0.5, rtol=1e-9)
    np.testing.assert_allclose(
        steps["0.position"][:, n:], np.column_stack([t, -2.0 * t]), atol=1e-12
    )
    np.testing.assert_allclose(
        steps["1.pose"][:, 5:], np.column_stack([np.sin(wrapped / 2), np.cos(wrapped / 2)])
    )


def _changed(run: RunRows, **arrays: np.ndarray) -> RunRows:
    fields = {name: getattr(run, name) for name in RunRows.__slots__} | arrays
    return RunRows(**fields)


# a run's array of another shape or type, and what the kernel says of the window 0..5
BAD = {
    "u of n + 1 columns": (
        lambda r: {"u": r.u[:, :-1]},
        r"u has shape \(5, {n1}\); expected \(5, {n2}\)",
    ),
    "q of fewer rows": (lambda r: {"q": r.q[:4]}, r"q has shape \(4, {n}\); expected \(5, {n}\)"),
    "base of 2 columns": (
        lambda r: {"base": r.base[:, :2]},
        r"base has shape \(5, 2\); expected \(5, 3\)",
    ),
    "pose of 5 columns": (
        lambda r: {"pose": r.pose[:, :5]},
        r"pose has shape \(5, 5\); expected \(5, 6\)",
    ),
    "pose_ref of 7 columns": (
        lambda r: {"pose_ref": np.zeros((r.t_s.size, 7))},
        r"pose_ref has shape \(5, 7\); expected \(5, 6\)",
    ),
    "float32 commands": (lambda r: {"u": r.u.astype(np.float32)}, "Buffer dtype mismatch"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_wrong_array_is_refused(robot, case: str) -> None:
    run = _run(np.random.default_rng(11), 10, robot.n_joints)
    change, message = BAD[case]
    n = robot.n_joints
    bad = _changed(run, **change(run))
    packer = RunPacker(robot, bad, CHANNELS, 0)
    with pytest.raises(ValueError, match=message.format(n=n, n1=n + 1, n2=n + 2)):
        packer.pack(0, 5)
