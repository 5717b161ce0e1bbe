"""The compiled arm kinematics (Pinocchio's C++ API) against pinocchio's Python API."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.compiled_arm import ARM_KERNEL_KINDS, PinocchioArm, compiled_arm
from coordtool.core.joints import joint_kind
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import run_controller
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot
from tests.support.vendor import KINOVA_TOML, ROBOT_DATA, write_robot

TOL = 1e-12


def _configuration(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of one coordinate per joint (cos, sin of a continuous one)."""
    out = np.empty(model.nq)
    for i, joint in enumerate(list(model.joints)[1:]):
        k = joint.idx_q
        if joint.nq == 2:
            out[k], out[k + 1] = np.cos(q[i]), np.sin(q[i])
        else:
            out[k] = q[i]
    return out


def _python_arm(model: pin.Model, frame: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's Python API at coordinates q (nv,)."""
    data = model.createData()
    conf = _configuration(model, q)
    J = pin.computeFrameJacobian(model, data, conf, frame, pin.LOCAL_WORLD_ALIGNED)
    return data.oMf[frame].homogeneous, J


def _fd_check(arm: PinocchioArm, q: np.ndarray, h: float = 1e-6) -> None:
    """J is the derivative of the pose: central differences, position and rotation rows."""
    n = q.size
    T, J = np.empty((4, 4)), np.empty((6, n))
    arm.kinematics(q, T, J)
    Tp, Tm, scratch = np.empty((4, 4)), np.empty((4, 4)), np.empty((6, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        arm.kinematics(q + dq, Tp, scratch)
        arm.kinematics(q - dq, Tm, scratch)
        lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        ang = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
        assert np.allclose(lin, J[:3, k], atol=1e-8), k
        assert np.allclose(ang, J[3:, k], atol=1e-8), k


# (URDF joint type, axis): every kind the kernel has, along x, y, z and an unaligned axis
_EVERY_KIND = [
    (kind, axis)
    for kind in ("revolute", "continuous", "prismatic")
    for axis in ("1 0 0", "0 1 0", "0 0 1", "0.3 -0.5 0.81" if kind != "prismatic" else "0.6 0 0.8")
]


def _every_kind_model() -> tuple[pin.Model, int]:
    """A serial chain with one joint of every kind the kernel has, odd placements and axes.

    Built from a URDF, as a robot's arm is (Pinocchio's parser picks the joint models:
    JointModelRX ... JointModelRevoluteUnboundedUnaligned), in an odd order of kinds.
    """
    rng = np.random.default_rng(3)
    order = rng.permutation(len(_EVERY_KIND))
    links = "".join(f'<link name="l{k}"/>' for k in range(len(order) + 2))
    joints = []
    for k, index in enumerate(order):
        kind, axis = _EVERY_KIND[index]
        xyz = " ".join(repr(float(x)) for x in rng.uniform(-0.3, 0.3, 3))
        rpy = " ".join(repr(float(x)) for x in rng.uniform(-1.0, 1.0, 3))
        joints.append(
            f'<joint name="j{k}" type="{kind}"><parent link="l{k}"/><child link="l{k + 1}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<axis xyz="{axis}"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
        )
    n = len(order)
    joints.append(
        f'<joint name="tool" type="fixed"><parent link="l{n}"/><child link="l{n + 1}"/>'
        '<origin xyz="0.05 0 0.12" rpy="0.1 -0.2 0.3"/></joint>'
    )
    model = pin.buildModelFromXML(f'<robot name="kinds">{links}{"".join(joints)}</robot>')
    kinds = sorted(j.shortname() for j in list(model.joints)[1:])
    assert kinds == sorted(ARM_KERNEL_KINDS)  # one of each
    return model, model.getFrameId(f"l{n + 1}")


def test_shipped_robot_equals_pinocchio_python():
    robot = load_robot()
    arm = compiled_arm(robot.model, robot.model.getFrameId(robot.config.ee_frame))
    assert arm is not None and arm.n == arm.nq == robot.n_joints
    rng = np.random.default_rng(0)
    T, J, T_alone = np.empty((4, 4)), np.empty((6, robot.n_joints)), np.empty((4, 4))
    for _ in range(300):
        q = rng.uniform(robot.q_min, robot.q_max)
        arm.pose(q, T_alone)  # the pose without the Jacobian, first: the same bits
        arm.kinematics(q, T, J)
        T_ref, J_ref = _python_arm(robot.model, robot.model.getFrameId(robot.config.ee_frame), q)
        assert np.abs(T - T_ref).max() <= TOL and np.abs(J - J_ref).max() <= TOL
        assert np.array_equal(T_alone, T)


def test_every_joint_kind_and_frame_placement_equal_pinocchio_python():
    """Continuous joints included: the kernel takes their angle, Pinocchio (cos, sin)."""
    model, frame = _every_kind_model()
    arm = compiled_arm(model, frame)
    assert arm is not None
    assert (arm.n, arm.nq) == (model.nv, model.nq) == (12, 16)
    rng = np.random.default_rng(1)
    T, J, T_alone = np.empty((4, 4)), np.empty((6, model.nv)), np.empty((4, 4))
    for _ in range(200):
        q = rng.uniform(-7.0, 7.0, model.nv)  # continuous angles past +-2 pi
        arm.pose(q, T_alone)
        arm.kinematics(q, T, J)
        T_ref, J_ref = _python_arm(model, frame, q)
        assert np.abs(T - T_ref).max() <= TOL and np.abs(J - J_ref).max() <= TOL
        assert np.array_equal(T_alone, T)
    # and the Jacobian is the derivative of the pose (finite differences)
    _fd_check(arm, rng.uniform(-4.0, 4.0, model.nv))


def test_the_kernel_has_every_kind_an_arm_joint_may_be():
    """Every Pinocchio joint model that core/joints.py takes as an arm joint is compiled."""
    models = {name for name in dir(pin) if name.startswith("JointModel")}
    assert {name for name in models if joint_kind(name) is not None} == set(ARM_KERNEL_KINDS)


@pytest.mark.parametrize("joint", [pin.JointModelSpherical(), pin.JointModelPlanar()])
def test_a_joint_kind_it_lacks_keeps_the_python_api(joint: object):
    """A ball or a planar joint (no arm joint: core/joints.py refuses them): no compiled arm."""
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
        arm.kinematics(np.zeros(model.nv), np.empty((4, 4)), np.empty((6, 2)))
    with pytest.raises(ValueError, match="expected"):  # Pinocchio's configuration is not q
        arm.kinematics(np.zeros(model.nq), np.empty((4, 4)), np.empty((6, model.nv)))
    with pytest.raises(ValueError, match="set_frame first"):
        PinocchioArm().kinematics(np.zeros(1), np.empty((4, 4)), np.empty((6, 1)))
    with pytest.raises(ValueError, match="T_out"):
        arm.pose(np.zeros(model.nv), np.empty((3, 4)))
    with pytest.raises(ValueError, match="expected"):
        arm.pose(np.zeros(model.nq), np.empty((4, 4)))
    with pytest.raises(ValueError, match="set_frame first"):
        PinocchioArm().pose(np.zeros(1), np.empty((4, 4)))
    with pytest.raises(ValueError, match="bad parent"):
        PinocchioArm().add_joint(0, 5, np.zeros(12), np.zeros(3))
    with pytest.raises(ValueError, match="unknown joint kind"):
        PinocchioArm().add_joint(12, 0, np.zeros(12), np.zeros(3))
    with pytest.raises(ValueError, match="after set_frame"):
        arm.add_joint(0, 0, np.zeros(12), np.zeros(3))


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


def _vendor_models() -> list[tuple[str, pin.Model]]:
    """Every URDF of example-robot-data that Pinocchio parses (one of its files it does not)."""
    out = []
    for path in sorted(ROBOT_DATA.rglob("*.urdf")):
        try:
            out.append((str(path.relative_to(ROBOT_DATA)), pin.buildModelFromUrdf(str(path))))
        except ValueError:
            continue
    return out


def test_every_vendor_urdf_is_compiled_continuous_joints_included():
    """TIAGo, PR2, Kinova ... whole (every chain to a leaf link): the compiled path, equal to
    Pinocchio's Python API at random joint coordinates (continuous angles past +-pi); the
    pose alone (pose(), computed first, from the state of another q) kinematics()'s bits."""
    models = _vendor_models()
    assert len(models) > 60
    with_continuous = [name for name, m in models if m.nq != m.nv]
    assert {"kinova_description/robots/kinova.urdf", "pr2_description/urdf/pr2.urdf",
            "tiago_description/robots/tiago_no_hand.urdf"} <= set(with_continuous)  # fmt: skip
    rng = np.random.default_rng(7)
    checked = 0
    for name, model in models:
        if model.nv == 0:
            continue
        parents = set(model.parents[1:])
        leaves = [
            f for f, frame in enumerate(model.frames)
            if frame.type == pin.FrameType.BODY and frame.parentJoint not in parents
            and frame.parentJoint > 0
        ]  # fmt: skip
        for frame in leaves:
            arm = compiled_arm(model, frame)
            assert arm is not None, (name, model.frames[frame].name)
            T, J, T_alone = np.empty((4, 4)), np.empty((6, model.nv)), np.empty((4, 4))
            for _ in range(3):
                q = rng.uniform(-4.0, 4.0, model.nv)
                arm.pose(q, T_alone)  # along the frame's support only, before kinematics
                arm.kinematics(q, T, J)
                T_ref, J_ref = _python_arm(model, frame, q)
                assert np.abs(T - T_ref).max() <= TOL, (name, model.frames[frame].name)
                assert np.abs(J - J_ref).max() <= TOL, (name, model.frames[frame].name)
                assert np.array_equal(T_alone, T), (name, model.frames[frame].name)
            checked += 1
    assert checked > 200


def test_kinova_continuous_joints_compiled_equal_python_and_finite_differences(tmp_path):
    """A vendor arm with three continuous joints loads onto the compiled path."""
    robot = load_robot(write_robot(tmp_path, KINOVA_TOML))
    assert robot.joints.kinds.count("continuous") == 3 and robot._compiled is not None
    python = MobileManipulator(robot.config, robot.model, robot.urdf_text, compiled=False)
    rng = np.random.default_rng(2)
    lo = np.where(np.isinf(robot.q_min), -9.0, robot.q_min)
    hi = np.where(np.isinf(robot.q_max), 9.0, robot.q_max)
    for _ in range(300):
        q = rng.uniform(lo, hi)
        a, b = robot.arm(q), python.arm(q)
        assert np.abs(a.T_arm_ee - b.T_arm_ee).max() <= TOL
        assert np.abs(a.J_a - b.J_a).max() <= TOL
    _fd_check(robot._compiled, rng.uniform(lo, hi))


@pytest.mark.parametrize("controller", ["traditional", "perceptive"])
def test_kinova_closed_loop_equals_the_python_kinematics(controller: str, tmp_path):
    """A simulation of the Kinova arm runs on the compiled kinematics, the Python trace."""
    compiled = load_robot(write_robot(tmp_path, KINOVA_TOML))
    python = MobileManipulator(compiled.config, compiled.model, compiled.urdf_text, compiled=False)
    scenario = load_scenario("spaceball")
    a, b = (
        run_controller(controller, robot, scenario.plant, scenario.controller,
                       build_inputs(scenario, robot, duration_s=3.0))
        for robot in (compiled, python)
    )  # fmt: skip
    assert a.steps == b.steps > 250
    for field in fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            np.testing.assert_allclose(x, y, rtol=0.0, atol=TOL, err_msg=field.name)
