"""The arm's Pinocchio model rebuilt in the compiled kernel: pose and Jacobian in one C++ call."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.kernels.arm import ARM_JOINT_KINDS, PinocchioArm

__all__ = ["ARM_KERNEL_KINDS", "PinocchioArm", "compiled_arm"]

ARM_KERNEL_KINDS: tuple[str, ...] = ARM_JOINT_KINDS
"""Pinocchio's joint models (shortname) the kernel has: revolute, continuous and prismatic."""

_KIND = {name: k for k, name in enumerate(ARM_JOINT_KINDS)}
_PRISMATIC = "JointModelPrismaticUnaligned"
_UNALIGNED = ("JointModelRevoluteUnaligned", _PRISMATIC, "JointModelRevoluteUnboundedUnaligned")


def _placement(M: pin.SE3) -> np.ndarray:
    """(12,) rotation (row-major) then translation of a placement."""
    return np.concatenate((np.asarray(M.rotation).ravel(), np.asarray(M.translation)))


def _axis(joint: pin.JointModel) -> np.ndarray:
    """The unit axis of an unaligned joint: its motion subspace S, constant for these kinds.

    (pinocchio's Python API has no ``axis`` of a RevoluteUnboundedUnaligned joint.)
    """
    data = joint.createData()
    joint.calc(data, np.asarray(joint.lieGroup().neutral, dtype=float))
    S = np.asarray(data.S, dtype=float).ravel()
    return S[:3].copy() if joint.shortname() == _PRISMATIC else S[3:].copy()


def compiled_arm(model: pin.Model, frame_id: int) -> PinocchioArm | None:
    """The same arm and end-effector frame in the compiled kernel, from the model's numbers.

    Every joint's kind, parent, placement and axis and the frame's parent joint and
    placement are copied, so Pinocchio's C++ templates compute what pinocchio (Python)
    computes for the model. The kernel takes one coordinate per joint (nv): a continuous
    joint's angle, turned into Pinocchio's (cos, sin) inside it.

    Args:
        model: the arm's model (as built from its URDF).
        frame_id: the end-effector frame.

    Returns:
        The kernel, or None when a joint is of a kind it does not have (ARM_JOINT_KINDS:
        revolute, continuous and prismatic, about x, y, z or an axis; e.g. a ball joint):
        the caller then keeps Pinocchio's Python API.
    """
    joints = list(model.joints)[1:]
    if any(j.shortname() not in _KIND for j in joints):
        return None
    arm = PinocchioArm()
    for index, joint in enumerate(joints, start=1):
        name = joint.shortname()
        axis = _axis(joint) if name in _UNALIGNED else np.zeros(3)
        added = arm.add_joint(
            _KIND[name], int(model.parents[index]), _placement(model.jointPlacements[index]), axis
        )
        assert added == index  # the same joint order, so q means the same
    frame = model.frames[frame_id]
    arm.set_frame(int(frame.parentJoint), _placement(frame.placement))
    return arm
