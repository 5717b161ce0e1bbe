"""Quaternions (x, y, z, w) of many rotations at once, for the poses a run log holds."""

from __future__ import annotations

import numpy as np

__all__ = [
    "quaternion_products",
    "quaternions_from_matrices",
]


def quaternions_from_matrices(R: np.ndarray) -> np.ndarray:
    """(K, 4) x, y, z, w of (K, 3, 3) rotations (Shepperd's method, as rosmsg's one-at-a-time).

    The sign is Shepperd's: w > 0 where the trace is positive, else the component of the
    largest diagonal element (the first of equals) is positive.
    """
    out = np.empty((R.shape[0], 4))
    tr = np.trace(R, axis1=1, axis2=2)
    pos = tr > 0
    if pos.any():
        Rp = R[pos]
        s = 2.0 * np.sqrt(tr[pos] + 1.0)
        out[pos] = np.column_stack(
            [
                (Rp[:, 2, 1] - Rp[:, 1, 2]) / s,
                (Rp[:, 0, 2] - Rp[:, 2, 0]) / s,
                (Rp[:, 1, 0] - Rp[:, 0, 1]) / s,
                s / 4,
            ]
        )
    diag = np.argmax(np.diagonal(R, axis1=1, axis2=2), axis=1)
    for i in range(3):
        sel = ~pos & (diag == i)
        if not sel.any():
            continue
        j, k = (i + 1) % 3, (i + 2) % 3
        Rs = R[sel]
        s = 2.0 * np.sqrt(1.0 + Rs[:, i, i] - Rs[:, j, j] - Rs[:, k, k])
        v = np.empty((Rs.shape[0], 4))
        v[:, i] = s / 4
        v[:, j] = (Rs[:, j, i] + Rs[:, i, j]) / s
        v[:, k] = (Rs[:, k, i] + Rs[:, i, k]) / s
        v[:, 3] = (Rs[:, k, j] - Rs[:, j, k]) / s
        out[sel] = v
    return out


def quaternion_products(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) Hamilton products a b of (..., 4) x, y, z, w quaternions (broadcast)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )
