"""The numpy /tf packing that coordtool.kernels.transforms compiled: its tests' oracle.

The package's implementation until the kernel, expression for expression: the kernel's
records must be these bytes.
"""

from __future__ import annotations

import numpy as np

from coordtool.logs.link_poses import LinkPoses
from coordtool.logs.run_packer import NS
from coordtool.logs.step_records import StepRecords, steps_records
from coordtool.logs.tf_packer import TfPacker
from tests.logs.run_oracle import cos, laid_out, planar_poses, sin

__all__ = ["link_vectors", "pack", "shepperd_signed"]


def shepperd_signed(q: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions q or -q, signed as quaternions_from_matrices signs them.

    For a unit quaternion, trace(R) = 4 w^2 - 1 = 3 w^2 - (x^2 + y^2 + z^2) and
    R_ii = w^2 - |v|^2 + 2 v_i^2, so a positive trace is 3 w^2 > |v|^2 and the largest
    diagonal element is the largest v_i^2; that component is made positive.
    """
    return q * _shepperd_signs(q)


def _shepperd_signs(q: np.ndarray) -> np.ndarray:
    """(..., 1) the factors 1 or -1 of shepperd_signed(q) = q * _shepperd_signs(q)."""
    x, y, z, w = np.moveaxis(q, -1, 0)
    xx, yy, zz = x * x, y * y, z * z
    largest = np.where((xx >= yy) & (xx >= zz), x, np.where(yy >= zz, y, z))  # argmax's first
    key = np.where(3.0 * (w * w) > xx + yy + zz, w, largest)
    return np.where(key < 0, -1.0, 1.0)[..., None]


def link_vectors(poses: LinkPoses, q: np.ndarray) -> np.ndarray:
    """(K, L, 7) LinkPoses.vectors of joints q (K, n) on its linear forms."""
    lin = poses.linear
    assert lin is not None
    half = q[:, np.maximum(lin.joint, 0)] * np.where(lin.joint >= 0, 0.5, 0.0)  # (K, L)
    ch, sh = cos(half)[..., None], sin(half)[..., None]
    out = np.empty((q.shape[0], lin.joint.size, 7))
    pos, quat = out[..., :3], out[..., 3:]
    # cos(theta) = 1 - 2 sin^2(theta / 2), sin(theta) = 2 sin(theta / 2) cos(theta / 2)
    np.multiply(1.0 - 2.0 * sh * sh, lin.u, out=pos)
    pos += lin.p0
    pos += (2.0 * sh * ch) * lin.v
    np.multiply(ch, lin.Q0, out=quat)
    quat += sh * lin.Q1
    quat *= _shepperd_signs(quat)
    return out


def pack(packer: TfPacker, a: int, b: int) -> StepRecords:
    """TfPacker.pack(a, b) in numpy, its records in a new array."""
    steps = packer._steps[a:b]
    lo = int(steps[0])
    w = packer.run.window(lo, int(steps[-1]) + 1)
    rows = steps - lo
    base = w.base[rows]
    t = packer._t[a:b]
    lay = packer.layout
    out = laid_out(lay, t)
    sec, nsec = t // NS, t % NS
    world = planar_poses(base)  # the base's pose, as in odom, signed as Shepperd's
    world[:, 3:] = shepperd_signed(world[:, 3:])
    poses = [world]
    moving = packer._link_poses
    if sum(name.startswith("0.T") for name in lay.dtype.names) > 1:  # links too
        q = w.q[rows]
        links = moving.vectors(q) if moving.linear is None else link_vectors(moving, q)
        poses += [links[:, i] for i in range(links.shape[1])]
    for i, pose in enumerate(poses):
        out[f"0.T{i}"] = pose
        out[f"0.s{i}_sec"], out[f"0.s{i}_nsec"] = sec, nsec
    return steps_records(t, lay.channel_ids, lay.bytes_of(out), lay.sizes, [None])
