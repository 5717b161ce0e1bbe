"""The compiled arm kinematics (Pinocchio's C++ API) against pinocchio's Python API."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.compiled_arm import PinocchioArm, compiled_arm
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import run_controller
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot

TOL = 1e-12


def _python_arm(model: pin.Model, frame: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = model.createData()
    J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    return data.oMf[frame].homogeneous, J


def _every_kind_model() -> tuple[pin.Model, int]:
    """A serial chain with one joint of every kind the kernel has, odd placements and axes."""
    rng = np.random.default_rng(3)
    axis = np.array([0.3, -0.5, 0.81])
    model = pin.Model()
    joints = [
        pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)),
        pin.JointModelPX(), pin.JointModelPY(), pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(np.array([0.6, 0.0, 0.8])),
    ]  # fmt: skip
    parent = 0
    for k, joint in enumerate(joints):
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)), rng.uniform(-0.3, 0.3, 3))
        parent = model.addJoint(parent, joint, placement, f"j{k}")
    tool = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.05, 0.0, 0.12]))
    frame = model.addFrame(pin.Frame("tool", parent, tool, pin.FrameType.OP_FRAME))
    return model, frame


def test_shipped_robot_equals_pinocchio_python():
    robot = load_robot()
    arm = compiled_arm(robot.model, robot.model.getFrameId(robot.config.ee_frame))
    assert arm is not None and arm.nq == robot.n_joints
    rng = np.random.default_rng(0)
    T, J = np.empty((4, 4)), np.empty((6, robot.n_joints))
    for _ in range(300):
        q = rng.uniform(robot.q_min, robot.q_max)
        arm.kinematics(q, T, J)
        T_ref, J_ref = _python_arm(robot.model, robot.model.getFrameId(robot.config.ee_frame), q)
        assert np.abs(T - T_ref).max() <= TOL and np.abs(J - J_ref).max() <= TOL


def test_every_joint_kind_and_frame_placement_equal_pinocchio_python():
    model, frame = _every_kind_model()
    arm = compiled_arm(model, frame)
    assert arm is not None
    rng = np.random.default_rng(1)
    T, J = np.empty((4, 4)), np.empty((6, model.nv))
    for _ in range(200):
        q = rng.uniform(-2.0, 2.0, model.nq)
        arm.kinematics(q, T, J)
        T_ref, J_ref = _python_arm(model, frame, q)
        assert np.abs(T - T_ref).max() <= TOL and np.abs(J - J_ref).max() <= TOL
    # and the Jacobian is the derivative of the pose (finite differences, position rows)
    q, h = rng.uniform(-1.0, 1.0, model.nq), 1e-6
    arm.kinematics(q, T, J)
    for k in range(model.nq):
        dq = np.zeros(model.nq)
        dq[k] = h
        Tp, Tm = np.empty((4, 4)), np.empty((4, 4))
        arm.kinematics(q + dq, Tp, np.empty((6, model.nv)))
        arm.kinematics(q - dq, Tm, np.empty((6, model.nv)))
        assert np.allclose((Tp[:3, 3] - Tm[:3, 3]) / (2 * h), J[:3, k], atol=1e-8)


@pytest.mark.parametrize("joint", [pin.JointModelRUBZ(), pin.JointModelSpherical()])
def test_a_joint_kind_it_lacks_keeps_the_python_api(joint: object):
    """A continuous joint (q held as cos, sin) or a ball joint: no compiled arm."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "hinge")
    model.addJoint(1, joint, pin.SE3.Identity(), "other")
    frame = model.addFrame(pin.Frame("tool", 2, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    assert compiled_arm(model, frame) is None


def test_wrong_shapes_are_refused():
    model, frame = _every_kind_model()
    arm = compiled_arm(model, frame)
    assert arm is not None
    with pytest.raises(ValueError, match="expected"):
        arm.kinematics(np.zeros(3), np.empty((4, 4)), np.empty((6, model.nv)))
    with pytest.raises(ValueError, match="expected"):
        arm.kinematics(np.zeros(model.nq), np.empty((4, 4)), np.empty((6, 2)))
    with pytest.raises(ValueError, match="set_frame first"):
        PinocchioArm().kinematics(np.zeros(1), np.empty((4, 4)), np.empty((6, 1)))
    with pytest.raises(ValueError, match="bad parent"):
        PinocchioArm().add_joint(0, 5, np.zeros(12), np.zeros(3))


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["traditional", "perceptive"])
def test_closed_loop_equals_the_python_kinematics(controller: str):
    """Both controllers on spaceball: the compiled step gives the Python step's trace."""
    compiled = load_robot()
    python = MobileManipulator(compiled.config, compiled.model, compiled.urdf_text, compiled=False)
    assert compiled._compiled is not None and python._compiled is None
    scenario = load_scenario("spaceball")
    traces = []
    for robot in (compiled, python):
        inputs = build_inputs(scenario, robot, duration_s=8.0)
        traces.append(run_controller(controller, robot, scenario.plant, scenario.controller,
                                     inputs))  # fmt: skip
    a, b = traces
    assert a.steps == b.steps > 700
    assert a.tail_s == b.tail_s
    for field in fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):  # NaN where NaN
            np.testing.assert_allclose(x, y, rtol=0.0, atol=TOL, err_msg=field.name)
