"""Batched quaternions against Pinocchio's, one rotation at a time."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.logs.quaternions import (
    quaternion_products,
    quaternions_from_matrices,
    shepperd_signed,
)


def _matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return pin.Quaternion(w, x, y, z).matrix()


def _random(n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_from_matrices_is_the_rotation_with_shepperds_sign() -> None:
    q = _random(200, 1)
    R = np.array([_matrix(x) for x in q])
    got = quaternions_from_matrices(R)
    for g, r in zip(got, R, strict=True):
        np.testing.assert_allclose(_matrix(g), r, atol=1e-14)
        key = 3 if np.trace(r) > 0 else int(np.argmax(np.diag(r)))
        assert g[key] > 0


def test_products_are_the_rotations_products() -> None:
    a, b = _random(40, 2), _random(40, 3)
    got = quaternion_products(a, b)
    for g, x, y in zip(got, a, b, strict=True):
        np.testing.assert_allclose(_matrix(g), _matrix(x) @ _matrix(y), atol=1e-14)
    table = quaternion_products(a[:, None], b[None])  # broadcast: every pair
    assert table.shape == (40, 40, 4)
    np.testing.assert_array_equal(table[np.arange(40), np.arange(40)], got)


def test_signed_as_from_matrices_away_from_ties() -> None:
    q = _random(2000, 4)
    flipped = np.where(np.random.default_rng(5).random(q.shape[0])[:, None] < 0.5, -q, q)
    expected = quaternions_from_matrices(np.array([_matrix(x) for x in q]))
    got = shepperd_signed(flipped)
    v2 = np.sort(q[:, :3] ** 2, axis=1)
    tie = (np.abs(3 * q[:, 3] ** 2 - v2.sum(axis=1)) < 1e-9) | (v2[:, 2] - v2[:, 1] < 1e-9)
    assert not tie.any()  # random quaternions: no ties
    np.testing.assert_allclose(got, expected, atol=1e-14)


def test_signed_keeps_the_rotation_at_ties() -> None:
    # |y| == |z| and a zero trace: both signs are Shepperd's, depending on rounding
    q = np.array([[0.5, 0.5, -0.5, 0.5], [0.0, np.sqrt(0.5), -np.sqrt(0.5), 0.0]])
    got = shepperd_signed(np.vstack([q, -q]))
    assert np.all(np.abs(np.abs(got[:2]) - np.abs(q)) == 0)
    np.testing.assert_array_equal(got[:2], got[2:])
