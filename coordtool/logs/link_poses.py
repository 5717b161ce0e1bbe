"""T_parent_child of an arm's links for many joint vectors at once, from its Pinocchio model."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from coordtool.kernels.transforms import LinearPoses
from coordtool.logs.quaternions import quaternion_products, quaternions_from_matrices

__all__ = ["LinkPoses", "rigid_pairs"]

_AXIS = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


def _rotations(axis: int, angle: np.ndarray) -> np.ndarray:
    """(K, 4, 4) rotations by angle (K,) [rad] about the x, y or z axis (0, 1, 2)."""
    j, k = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((angle.size, 4, 4))
    out[:, axis, axis] = out[:, 3, 3] = 1.0
    out[:, j, j], out[:, k, k], out[:, j, k], out[:, k, j] = c, c, -s, s
    return out


def _linear_form(A: np.ndarray, axis: int, B: np.ndarray) -> tuple[np.ndarray, ...]:
    """p0, u, v (3,) and Q0, Q1 (4,) of A R_axis(theta) B, A and B (4, 4) rigid transforms.

    Its translation is p0 + cos(theta) u + sin(theta) v and its quaternion
    cos(theta/2) Q0 + sin(theta/2) Q1 (q_A q_B and q_A e q_B, e the axis as a pure
    quaternion). R_axis(theta) = e e^T + cos(theta) (I - e e^T) + sin(theta) [e]x, e the
    unit axis.
    """
    e = np.eye(3)[axis]
    Ra, pa, pb = A[:3, :3], A[:3, 3], B[:3, 3]
    along = e * (e @ pb)
    qa, qb = quaternions_from_matrices(np.stack([Ra, B[:3, :3]]))
    qe = quaternion_products(qa, np.append(e, 0.0))
    return (
        pa + Ra @ along,
        Ra @ (pb - along),
        Ra @ np.cross(e, pb),
        quaternion_products(qa, qb),
        quaternion_products(qe, qb),
    )


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    """(..., 4, 4) inverses of rigid transforms (R^T, -R^T p)."""
    out = np.zeros_like(T)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def rigid_pairs(model: pin.Model, links: Sequence[tuple[str, str]]) -> list[bool]:
    """Whether each (parent frame, child frame) pair is fixed: both frames on one body.

    A URDF fixed joint joins its links into one Pinocchio body (same parent joint), so a
    pair across a fixed joint is fixed too; such a T_parent_child never changes.
    """
    frames = model.frames
    return [
        frames[model.getFrameId(a)].parentJoint == frames[model.getFrameId(b)].parentJoint
        for a, b in links
    ]


class LinkPoses:
    """T_parent_child of (parent frame, child frame) pairs of a model, for joints q (K, n).

    Arms of revolute joints about their local x, y or z axes (what URDF revolute joints
    with such axes become) are computed for all K at once; any other joint falls back to
    Pinocchio's forward kinematics one joint vector at a time.

    Attributes:
        linear: each pair's pose as a linear form in its joint's angle (compiled), where
            each pair is within one joint or across one of such an arm; else None.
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
        self.linear = self._linear_forms() if self._batched else None

    def _linear_forms(self) -> LinearPoses | None:
        """The pairs as linear forms, if each is within one joint or across one (else None)."""
        model = self._model
        terms: list[tuple[int, *tuple[np.ndarray, ...]]] = []
        for a, b in self._ids:
            fa, fb = model.frames[a], model.frames[b]
            inv_a = _rigid_inverse(fa.placement.homogeneous)
            if fa.parentJoint == fb.parentJoint:
                T = inv_a @ fb.placement.homogeneous
                quat = quaternions_from_matrices(T[None, :3, :3])[0]
                terms.append((-1, T[:3, 3], np.zeros(3), np.zeros(3), quat, np.zeros(4)))
            elif model.parents[fb.parentJoint] == fa.parentJoint:
                j = fb.parentJoint
                A = inv_a @ model.jointPlacements[j].homogeneous
                form = _linear_form(A, self._axes[j - 1], fb.placement.homogeneous)
                terms.append((model.joints[j].idx_q, *form))
            else:
                return None
        if not terms:
            return None
        cols = list(zip(*terms, strict=True))
        return LinearPoses(np.array(cols[0]), *(np.array(c, dtype=float) for c in cols[1:]))

    def vectors(self, q: np.ndarray) -> np.ndarray:
        """(K, L, 7) x y z [m] and quaternion x y z w of every pair's T_parent_child.

        The quaternions are signed as logs.quaternions.quaternions_from_matrices signs
        those of the matrices of __call__ (which this equals to rounding).
        """
        if self.linear is not None:
            return self.linear.vectors(q)
        T = self(q)
        k, n = T.shape[:2]
        quat = quaternions_from_matrices(T.reshape(-1, 4, 4)[:, :3, :3]).reshape(k, n, 4)
        return np.concatenate([T[:, :, :3, 3], quat], axis=2)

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
