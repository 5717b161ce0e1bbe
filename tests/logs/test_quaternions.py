"""Batched quaternions against Pinocchio's, one rotation at a time."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.logs.quaternions import (
    quaternion_products,
    quaternions_from_matrices,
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
