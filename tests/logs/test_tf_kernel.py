"""/tf packed by the compiled kernel: byte for byte the numpy it replaced (tests/logs/tf_oracle)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coordtool.logs.link_poses import LinkPoses
from coordtool.logs.quaternions import quaternions_from_matrices
from coordtool.logs.run_packer import RunRows
from coordtool.logs.tf_packer import TfPacker
from coordtool.settings.robot import load_robot
from tests.logs import tf_oracle
from tests.support.vendor import KINOVA_TOML, write_robot


def _bits(a: np.ndarray) -> np.ndarray:
    """The float64 values' bits: -0.0 is not 0.0, NaNs compare by payload."""
    return np.ascontiguousarray(a).view(np.uint64)


def _angles(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Joint angles [rad]: ordinary, large, at multiples of pi / 6 and their neighbours, +-0."""
    n = int(np.prod(shape))
    special = np.concatenate(
        [np.arange(-24, 25) * np.pi / 6, [0.0, -0.0, 1e-300, -5e-324, 2 * np.pi / 3]]
    )
    special = np.concatenate([special, np.nextafter(special, np.inf), np.nextafter(special, -1)])
    kinds = rng.integers(0, 4, n)
    values = np.where(kinds == 0, rng.uniform(-4, 4, n), rng.choice(special, n))
    values = np.where(kinds == 2, rng.uniform(-1e6, 1e6, n), values)
    values = np.where(kinds == 3, rng.choice([1e15, -3e17, 1e300, -0.0, 0.0], n), values)
    return values.reshape(shape)


def _pairs(robot) -> list[tuple[str, str]]:
    return [(a, b) for a, b, _ in robot.arm_link_poses(robot.home) if a != "arm_root"]


@pytest.mark.parametrize("seed", range(3))
def test_link_vectors_are_numpys_bytes(robot, seed: int) -> None:
    pairs = _pairs(robot)
    poses = LinkPoses(robot.model, pairs)
    assert poses.linear is not None and 0 in poses.linear.joint  # the msu arm: linear forms
    rng = np.random.default_rng(seed)
    for k in (1, 2, 500):
        q = _angles(rng, (k, robot.n_joints))
        got = poses.vectors(q)
        assert got.shape == (k, len(pairs), 7)
        np.testing.assert_array_equal(_bits(got), _bits(tf_oracle.link_vectors(poses, q)))
    q = np.full((3, robot.n_joints), np.nan)  # NaN in, NaN out, as numpy's
    q[1] = np.inf
    with np.errstate(invalid="ignore"):
        expected = tf_oracle.link_vectors(poses, q)
    np.testing.assert_array_equal(_bits(poses.vectors(q)), _bits(expected))


def test_constant_pairs_are_numpys_bytes(robot) -> None:
    """The pairs within one body (/tf_static's): half angle q[0] * 0.0, -0.0 for q[0] < 0."""
    rigid = [("arm_link_7", "ee_link"), ("arm_link_3", "arm_link_3")]
    poses = LinkPoses(robot.model, rigid)
    assert poses.linear is not None and np.all(poses.linear.joint == -1)
    q = np.array([robot.home, -robot.home - 1.0, np.zeros(robot.n_joints)])
    np.testing.assert_array_equal(_bits(poses.vectors(q)), _bits(tf_oracle.link_vectors(poses, q)))


def test_linear_vectors_are_the_matrices_translation_and_quaternion(robot) -> None:
    """Against the transforms of __call__, away from the sign's ties (test_link_poses's)."""
    poses = LinkPoses(robot.model, _pairs(robot))
    q = robot.home + np.random.default_rng(9).uniform(-3, 3, (300, robot.n_joints))
    got, T = poses.vectors(q), poses(q)
    quat = quaternions_from_matrices(T.reshape(-1, 4, 4)[:, :3, :3]).reshape(got[..., 3:].shape)
    np.testing.assert_allclose(got[..., :3], T[..., :3, 3], atol=1e-14)
    np.testing.assert_allclose(np.abs(np.sum(got[..., 3:] * quat, axis=-1)), 1.0, atol=1e-14)


def test_a_q_of_too_few_joints_is_refused(robot) -> None:
    poses = LinkPoses(robot.model, _pairs(robot))
    with pytest.raises(ValueError, match="q has 3 columns; expected >= 7"):
        poses.vectors(np.zeros((2, 3)))


class _Run:
    """A run held whole, read window by window (a RunWindows)."""

    def __init__(self, t_s: np.ndarray, base: np.ndarray, q: np.ndarray) -> None:
        self.controller, self.t_s, self._base, self._q = "c", t_s, base, q

    def window(self, lo: int, hi: int) -> RunRows:
        nan = np.full((hi - lo, 6), np.nan)
        u = np.zeros((hi - lo, 2 + self._q.shape[1]))
        return RunRows("c", self.t_s[lo:hi], nan, nan, u, self._base[lo:hi], self._q[lo:hi])


def _run(rng: np.random.Generator, k: int, n: int) -> _Run:
    """k steps at uneven times (repeats too) of random base poses and joints."""
    t_s = np.cumsum(rng.choice([0.0, 0.01, 0.01, 0.013, 0.05], size=k))
    base = np.column_stack([rng.normal(0, 3, (k, 2)), _angles(rng, (k,))])
    base[rng.random(k) < 0.1, :2] = -0.0
    return _Run(t_s, base, _angles(rng, (k, n)))


def _windows(rng: np.random.Generator, n: int) -> list[tuple[int, int]]:
    """Consecutive windows a..b covering 0..n, of 1 message and more."""
    ends = np.unique(np.concatenate([rng.integers(1, n + 1, rng.integers(1, 8)), [n]]))
    starts = np.concatenate([[0], ends[:-1]])
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def _same(got, expected) -> None:
    np.testing.assert_array_equal(got.blob, expected.blob)
    for name in ("step_bytes", "t_ns", "channel_ids", "present", "offsets"):
        a, b = getattr(got, name), getattr(expected, name)
        assert a.dtype == b.dtype and a.flags.c_contiguous
        np.testing.assert_array_equal(a, b)


@pytest.fixture(scope="module")
def kinova(tmp_path_factory):
    """A vendor arm of continuous joints: its links' poses are Pinocchio's (no linear forms)."""
    return load_robot(write_robot(tmp_path_factory.mktemp("kinova"), KINOVA_TOML))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("t0_ns", [0, 7, -5 * 10**9 - 3, 3 * 10**18])  # int32 sec wraps too
def test_pack_is_numpys_bytes(robot, seed: int, t0_ns: int) -> None:
    rng = np.random.default_rng(seed)
    run = _run(rng, int(rng.integers(1, 400)), robot.n_joints)
    packer = TfPacker(robot, run, 3, t0_ns, float(rng.choice([7.0, 20.0, 1e6])))
    assert packer._link_poses.linear is not None
    for a, b in _windows(rng, packer.steps):
        expected = tf_oracle.pack(packer, a, b)
        _same(packer.pack(a, b), expected)
    one = packer.pack(0, 1)  # a window of one, read-only: the buffer keeps the template
    assert one.blob.size == packer.layout.template.size and not one.blob.flags.writeable


def test_pack_of_an_arm_of_other_joints_is_numpys_bytes(kinova) -> None:
    rng = np.random.default_rng(11)
    run = _run(rng, 60, kinova.n_joints)
    packer = TfPacker(kinova, run, 1, 10**9, 30.0)
    assert packer._link_poses.linear is None and packer._given
    for a, b in _windows(rng, packer.steps):
        _same(packer.pack(a, b), tf_oracle.pack(packer, a, b))


def test_the_base_quaternion_is_numpys_bytes_at_ties(robot) -> None:
    """theta where 3 w^2 and z^2 nearly tie (+-2 pi / 3), where z is 0 (-0.0 x, y when w < 0)."""
    theta = np.array([2 * np.pi / 3, -2 * np.pi / 3, 0.0, -0.0, 2 * np.pi, -2 * np.pi, np.pi])
    theta = np.concatenate([theta, np.nextafter(theta, np.inf), np.nextafter(theta, -np.inf)])
    k = theta.size
    base = np.column_stack([np.zeros(k), -np.zeros(k), theta])
    run = _Run(np.arange(k) * 0.01, base, np.zeros((k, robot.n_joints)))
    packer = TfPacker(robot, run, 0, 0, 1e6)
    got = packer.pack(0, k)
    _same(got, tf_oracle.pack(packer, 0, k))
    world = got.blob.view(packer.layout.dtype)["0.T0"]
    flipped = np.signbit(world[:, 5]) != np.signbit(np.sin(theta / 2))  # -q: x, y are -0.0
    assert flipped.any() and not flipped.all()
    np.testing.assert_array_equal(np.signbit(world[:, 3:5]), np.column_stack([flipped, flipped]))


def test_oracle_signs_as_from_matrices() -> None:
    """The oracle's Shepperd sign is quaternions_from_matrices' (away from ties)."""
    q = np.random.default_rng(4).normal(size=(2000, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    flipped = np.where(np.random.default_rng(5).random(q.shape[0])[:, None] < 0.5, -q, q)
    matrices = np.array([pin.Quaternion(w, x, y, z).matrix() for x, y, z, w in q])
    v2 = np.sort(q[:, :3] ** 2, axis=1)
    tie = (np.abs(3 * q[:, 3] ** 2 - v2.sum(axis=1)) < 1e-9) | (v2[:, 2] - v2[:, 1] < 1e-9)
    assert not tie.any()  # random quaternions: no ties
    expected = quaternions_from_matrices(matrices)
    np.testing.assert_allclose(tf_oracle.shepperd_signed(flipped), expected, atol=1e-14)


def test_oracle_keeps_the_rotation_at_ties() -> None:
    # |y| == |z| and a zero trace: both signs are Shepperd's, depending on rounding
    q = np.array([[0.5, 0.5, -0.5, 0.5], [0.0, np.sqrt(0.5), -np.sqrt(0.5), 0.0]])
    got = tf_oracle.shepperd_signed(np.vstack([q, -q]))
    assert np.all(np.abs(np.abs(got[:2]) - np.abs(q)) == 0)
    np.testing.assert_array_equal(got[:2], got[2:])


class _BadRun(_Run):
    """A run whose windows hold too few rows, or a base or joints of too few columns."""

    def __init__(self, run: _Run, rows: int, base_cols: int, q_cols: int) -> None:
        super().__init__(run.t_s, run._base, run._q)
        self.cut = (slice(rows), slice(base_cols)), (slice(rows), slice(q_cols))

    def window(self, lo: int, hi: int) -> RunRows:
        w = super().window(lo, hi)
        base, q = self.cut
        return RunRows(w.controller, w.t_s, w.pose, w.pose_ref, w.u, w.base[base], w.q[q])


@pytest.mark.parametrize(
    ("cut", "error", "message"),
    [
        ((1, 3, 7), IndexError, r"steps\[i\] - steps\[a\] = 5; expected 0 <="),
        ((None, 2, 7), ValueError, "base has 2 columns; expected 3"),
        ((None, 3, 4), ValueError, "q has 4 columns; expected >= 7"),
    ],
)
def test_wrong_windows_are_refused(robot, cut, error, message) -> None:
    """The kernel's checks of the windows pack gives it: an error, never a bad read."""
    run = _run(np.random.default_rng(12), 50, robot.n_joints)
    run.t_s = np.arange(50) * 0.01  # 20 Hz: every fifth step
    with pytest.raises(error, match=message):
        TfPacker(robot, _BadRun(run, *cut), 0, 0, 20.0).pack(0, 2)
    packer = TfPacker(robot, run, 0, 0, 20.0)
    np.testing.assert_array_equal(packer.pack(0, 2).blob, tf_oracle.pack(packer, 0, 2).blob)
