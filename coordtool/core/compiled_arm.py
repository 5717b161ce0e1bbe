"""The arm's Pinocchio model rebuilt in the compiled kernel: pose and Jacobian in one C++ call."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.kernels.arm import ARM_JOINT_KINDS, PinocchioArm

__all__ = ["PinocchioArm", "compiled_arm"]

_KIND = {name: k for k, name in enumerate(ARM_JOINT_KINDS)}
_UNALIGNED = ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned")


def _placement(M: pin.SE3) -> np.ndarray:
    """(12,) rotation (row-major) then translation of a placement."""
    return np.concatenate((np.asarray(M.rotation).ravel(), np.asarray(M.translation)))


def compiled_arm(model: pin.Model, frame_id: int) -> PinocchioArm | None:
    """The same arm and end-effector frame in the compiled kernel, from the model's numbers.

    Every joint's kind, parent, placement and axis and the frame's parent joint and
    placement are copied, so Pinocchio's C++ templates compute what pinocchio (Python)
    computes for the model.

    Args:
        model: the arm's model (as built from its URDF).
        frame_id: the end-effector frame.

    Returns:
        The kernel, or None when a joint is of a kind it does not have (ARM_JOINT_KINDS;
        e.g. a continuous joint, whose Pinocchio q is (cos, sin)): the caller then keeps
        Pinocchio's Python API.
    """
    joints = list(model.joints)[1:]
    if any(j.shortname() not in _KIND for j in joints):
        return None
    arm = PinocchioArm()
    for index, joint in enumerate(joints, start=1):
        name = joint.shortname()
        axis = np.asarray(joint.extract().axis, dtype=float) if name in _UNALIGNED else np.zeros(3)
        added = arm.add_joint(
            _KIND[name], int(model.parents[index]), _placement(model.jointPlacements[index]), axis
        )
        assert added == index  # the same joint order, so q means the same
    frame = model.frames[frame_id]
    arm.set_frame(int(frame.parentJoint), _placement(frame.placement))
    return arm
