"""T_parent_child of an arm's links for many joint vectors at once, from its Pinocchio model."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

__all__ = ["LinkPoses"]

_AXIS = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


def _rotations(axis: int, angle: np.ndarray) -> np.ndarray:
    """(K, 4, 4) rotations by angle (K,) [rad] about the x, y or z axis (0, 1, 2)."""
    j, k = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((angle.size, 4, 4))
    out[:, axis, axis] = out[:, 3, 3] = 1.0
    out[:, j, j], out[:, k, k], out[:, j, k], out[:, k, j] = c, c, -s, s
    return out


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    """(..., 4, 4) inverses of rigid transforms (R^T, -R^T p)."""
    out = np.zeros_like(T)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


class LinkPoses:
    """T_parent_child of (parent frame, child frame) pairs of a model, for joints q (K, n).

    Arms of revolute joints about their local x, y or z axes (what URDF revolute joints
    with such axes become) are computed for all K at once; any other joint falls back to
    Pinocchio's forward kinematics one joint vector at a time.
    """

    def __init__(
        self,
        model: pin.Model,
        links: Sequence[tuple[str, str]],
        configuration: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """Args: configuration maps joint coordinates (n,) to Pinocchio's q (nq,)."""
        self._model, self._data = model, model.createData()
        self._configuration = configuration
        self._ids = [(model.getFrameId(a), model.getFrameId(b)) for a, b in links]
        joints = list(model.joints)[1:]
        self._axes = [_AXIS.get(j.shortname(), -1) for j in joints]
        self._batched = all(a >= 0 for a in self._axes) and model.nq == len(joints)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """(K, L, 4, 4) T_parent_child of every pair, for joints q (K, n) [rad]."""
        needed = sorted({f for pair in self._ids for f in pair})
        world = self._frames_batched(q, needed) if self._batched else self._frames_one(q, needed)
        at = {f: i for i, f in enumerate(needed)}
        parents = world[:, [at[p] for p, _ in self._ids]]
        children = world[:, [at[c] for _, c in self._ids]]
        return _rigid_inverse(parents) @ children

    def _frames_batched(self, q: np.ndarray, frames: list[int]) -> np.ndarray:
        """(K, F, 4, 4) model-frame poses of frames, joint by joint for all K at once."""
        model = self._model
        k = q.shape[0]
        oMi = [np.broadcast_to(np.eye(4), (k, 4, 4))]
        for j, axis in enumerate(self._axes, start=1):
            joint = model.joints[j]
            placed = oMi[model.parents[j]] @ model.jointPlacements[j].homogeneous
            oMi.append(placed @ _rotations(axis, q[:, joint.idx_q]))
        out = np.empty((k, len(frames), 4, 4))
        for i, f in enumerate(frames):
            frame = model.frames[f]
            out[:, i] = oMi[frame.parentJoint] @ frame.placement.homogeneous
        return out

    def _frames_one(self, q: np.ndarray, frames: list[int]) -> np.ndarray:
        """(K, F, 4, 4) model-frame poses of frames, by Pinocchio, one joint vector at a time."""
        model, data = self._model, self._data
        out = np.empty((q.shape[0], len(frames), 4, 4))
        for k in range(q.shape[0]):
            qk = q[k] if self._configuration is None else self._configuration(q[k])
            pin.framesForwardKinematics(model, data, qk)
            for i, f in enumerate(frames):
                out[k, i] = data.oMf[f].homogeneous
        return out
