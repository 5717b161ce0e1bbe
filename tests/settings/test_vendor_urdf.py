"""Robots from vendor URDFs: the reduced arm, the wheels and the mount against the whole model."""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.plant import Plant
from coordtool.core.settings import PlantSettings
from coordtool.errors import BadConfigError
from coordtool.settings.robot import load_robot, robot_from_data
from tests.support.vendor import KINOVA, KINOVA_TOML, PANDA, TIAGO, UR5, write_robot

TIAGO_TOML = f"""
urdf = "{TIAGO}"
ee_frame = "arm_tool_link"
arm_root = "torso_lift_link"
home = [1.27, -0.27, -1.73, 1.33, 1.31, -0.77, 0.52]
[locked]
torso_lift_joint = 0.15
[base]
model = "differential"
"""


def _whole_robot_ee(urdf, ee: str, values: dict[str, float]) -> np.ndarray:
    """T_root_ee of the URDF's whole Pinocchio model with the named joints at values."""
    model = pin.buildModelFromUrdf(str(urdf))
    q = pin.neutral(model)
    for name, value in values.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:
            q[joint.idx_q : joint.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            q[joint.idx_q] = value
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(ee)].homogeneous


def _fd_arm_jacobian(robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for e in np.eye(q.size):
        Tp, Tm = robot.arm(q + h * e).T_arm_ee.copy(), robot.arm(q - h * e).T_arm_ee.copy()
        lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        ang = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
        cols.append(np.concatenate([lin, ang]))
    return np.array(cols).T


def _manipulability(robot, q: np.ndarray) -> float:
    J = robot.arm(q).J_a
    return float(np.sqrt(np.linalg.det(J @ J.T)))


def test_tiago_torso_locked_matches_the_whole_robot(tmp_path):
    robot = load_robot(write_robot(tmp_path, TIAGO_TOML))
    assert robot.joint_names == tuple(f"arm_{i}_joint" for i in range(1, 8))
    assert dict(robot.config.locked)["torso_lift_joint"] == 0.15
    # the wheels from the URDF's own numbers: joint origins y = +-0.2022, cylinder radius
    text = TIAGO.read_text()
    root = ET.fromstring(text)
    wheel = {j.get("name"): j for j in root.findall("joint")}
    y_left = float(wheel["wheel_left_joint"].find("origin").get("xyz").split()[1])
    radius = float(re.search(r'<link name="wheel_left_link">.*?radius="([0-9.]+)"', text, re.S)[1])
    assert robot.wheel_radius == radius
    assert robot.track_width == pytest.approx(2 * y_left, abs=1e-12)
    assert robot.wheel_joint_names == ("wheel_left_joint", "wheel_right_joint")
    assert robot.config.base.model == "differential"
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.q_min, robot.q_max)
        values = dict(zip(robot.joint_names, q, strict=True)) | {"torso_lift_joint": 0.15}
        T_root_ee = _whole_robot_ee(TIAGO, "arm_tool_link", values)
        # base frame: between the wheels on the ground (the wheel centres are at z = radius)
        T_root_base = np.eye(4)
        T_root_base[2, 3] = 0.0
        T_base_ee = robot.T_base_arm @ robot.arm(q).T_arm_ee
        np.testing.assert_allclose(T_root_base @ T_base_ee, T_root_ee, atol=1e-12)


def test_prismatic_torso_is_an_arm_joint(tmp_path):
    text = f"""urdf = "{TIAGO}"
ee_frame = "arm_tool_link"
home = [0.1, 1.27, -0.27, -1.73, 1.33, 1.31, -0.77, 0.52]
"""
    robot = load_robot(write_robot(tmp_path, text))
    assert robot.joint_names[0] == "torso_lift_joint"
    assert robot.joints.kinds[0] == "prismatic"
    assert (robot.q_min[0], robot.q_max[0], robot.qd_max[0]) == (0.0, 0.35, 0.07)
    q = np.asarray(robot.home)
    J = robot.arm(q).J_a
    np.testing.assert_allclose(J, _fd_arm_jacobian(robot, q), atol=1e-8)
    w, grad = robot.manipulability_gradient(J)
    fd = [
        (_manipulability(robot, q + 1e-6 * e) - _manipulability(robot, q - 1e-6 * e)) / 2e-6
        for e in np.eye(q.size)
    ]
    assert w == pytest.approx(_manipulability(robot, q), rel=1e-12)
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-9)


def test_continuous_joints_are_unbounded_angles(tmp_path):
    robot = load_robot(write_robot(tmp_path, KINOVA_TOML))
    assert robot.model.nq == 9 and robot.model.nv == robot.n_joints == 6
    kinds = ("continuous", "revolute", "revolute", "continuous", "revolute", "continuous")
    assert robot.joints.kinds == kinds
    assert np.isinf(robot.q_min[[0, 3, 5]]).all() and np.isinf(robot.q_max[[0, 3, 5]]).all()
    q = np.asarray(robot.home)
    values = dict(zip(robot.joint_names, q, strict=True))
    T = _whole_robot_ee(KINOVA, "j2s6s200_end_effector", values)
    np.testing.assert_allclose(robot.arm(q).T_arm_ee, T, atol=1e-12)
    np.testing.assert_allclose(robot.arm(q).J_a, _fd_arm_jacobian(robot, q), atol=1e-8)
    # the plant turns a continuous joint past any angle; nq 2 stays inside Pinocchio
    plant = Plant(robot, PlantSettings().as_ideal(), np.zeros(3), q, 0.01, seed=0)
    u = np.zeros(2 + 6)
    u[2] = 0.5 * robot.qd_max[0]
    for _ in range(200):
        plant.step(u, False, False)
    assert plant.q[0] == pytest.approx(q[0] + robot.qd_max[0], abs=1e-9)
    assert plant.q[0] > np.pi


@pytest.mark.parametrize(("urdf", "ee"), [(UR5, "tool0"), (PANDA, "panda_hand")])
def test_arm_only_urdf_needs_the_base_numbers(tmp_path, urdf, ee):
    text = f'urdf = "{urdf}"\nee_frame = "{ee}"\nhome = [0, 0, 0, 0, 0, 0]\n'
    with pytest.raises(
        BadConfigError,
        match=r"\[base\]: missing key 'wheel_radius_m' \(the URDF has no wheel joints",
    ):
        load_robot(write_robot(tmp_path, text))


@pytest.mark.parametrize(
    ("top", "tables", "message"),
    [
        ("", "[locked]\nelbow = 0.1", r"\[locked\]: 'elbow' is not a movable joint of .*tiago"),
        (
            "",
            "[locked]\ntorso_lift_joint = 0.5",
            r"locked joint 'torso_lift_joint' = 0.5: outside its limits \[0, 0.35\]",
        ),
        ('arm_root = "head_1_link"', "", r"arm_root 'head_1_link' is not on the chain"),
        ('arm_root = "nowhere"', "", r"arm_root 'nowhere' is not a frame of"),
        (
            "",
            "[joints.arm_1_joint]\nvelocity = 0",
            r"joint 'arm_1_joint' has no velocity limit \(0\): set \[joints.arm_1_joint\] velocity",
        ),
        ("", "[joints.head_1_joint]\nlower = 0", r"\[joints.head_1_joint\]: not an arm joint"),
        ("", "[joints.arm_1_joint]\nlow = 0", r"\[joints.arm_1_joint\]: unknown key 'low'"),
        (
            'wheel_joints = ["wheel_left_joint"]',
            "",
            r"wheel_joints = \['wheel_left_joint'\]: expected 2 or 4",
        ),
        ("", '[base]\nmodel = "tank"', r"\[base\] model = 'tank': expected one of differential"),
    ],
)
def test_bad_vendor_robot_is_one_clear_error(tmp_path, top, tables, message):
    text = f"""urdf = "{TIAGO}"
ee_frame = "arm_tool_link"
home = [0.1, 1.27, -0.27, -1.73, 1.33, 1.31, -0.77, 0.52]
{top}
{tables}
"""
    with pytest.raises(BadConfigError, match=message):
        load_robot(write_robot(tmp_path, text))


def test_unsupported_joint_on_the_chain_is_named(tmp_path):
    text = TIAGO.read_text().replace(
        '<joint name="arm_4_joint" type="revolute">', '<joint name="arm_4_joint" type="planar">'
    )
    (tmp_path / "t.urdf").write_text(text)
    toml = 'urdf = "t.urdf"\nee_frame = "arm_tool_link"\nhome = [0, 0, 0, 0, 0, 0, 0, 0]\n'
    with pytest.raises(
        BadConfigError,
        match=r"arm joint 'arm_4_joint' is a JointModelPlanar; expected one of revolute, "
        r"continuous, prismatic: lock it",
    ):
        load_robot(write_robot(tmp_path, toml))


def test_wheels_from_a_mesh_need_the_radius(tmp_path):
    text = TIAGO.read_text()
    text = re.sub(
        r'(<link name="wheel_(left|right)_link">.*?<collision>.*?)<cylinder[^>]*/>',
        r'\1<mesh filename="wheel.stl"/>',
        text,
        flags=re.S,
    )
    (tmp_path / "t.urdf").write_text(text)
    toml = TIAGO_TOML.replace(str(TIAGO), "t.urdf")
    with pytest.raises(
        BadConfigError, match=r"missing key 'wheel_radius_m' \(the wheels' collision geometry"
    ):
        load_robot(write_robot(tmp_path, toml))
    robot = load_robot(write_robot(tmp_path, toml + "wheel_radius_m = 0.1\n"))
    assert robot.wheel_radius == 0.1
    assert robot.config.mount.xyz_m[2] == pytest.approx(1.0385 - (0.0985 - 0.1), abs=1e-12)


def test_differential_base_turns_exactly_and_efficiency_one_is_accepted(tmp_path):
    robot = load_robot(write_robot(tmp_path, TIAGO_TOML))
    skid = load_robot(
        write_robot(tmp_path, TIAGO_TOML.replace("differential", "skid-steer"), "s.toml")
    )
    settings = PlantSettings(slip_v_std=0.0, slip_omega_std=0.0, turning_efficiency=0.8)
    PlantSettings(turning_efficiency=1.0)  # accepted
    u = np.zeros(2 + robot.n_joints)
    u[:2] = (-1.0, 1.0)
    turned = []
    for r in (robot, skid):
        plant = Plant(r, settings, np.zeros(3), np.asarray(r.home), 0.01, seed=0)
        for _ in range(300):
            plant.step(u, False, False)
        turned.append(plant.base[2])
    assert turned[1] == pytest.approx(0.8 * turned[0], rel=1e-9)


def test_without_home_the_arm_starts_mid_range_and_continuous_joints_at_zero(tmp_path):
    data = {
        "urdf": str(KINOVA),
        "ee_frame": "j2s6s200_end_effector",
        "base": {"wheel_radius_m": 0.1, "track_width_m": 0.5},
        "mount": {"xyz_m": [0.2, 0.0, 0.4]},
    }
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no inf - inf for the unbounded joints
        robot = robot_from_data(data, tmp_path / "robot.toml")
    bounded = np.isfinite(robot.q_max - robot.q_min)
    assert list(bounded) == [False, True, True, False, True, False]
    home = np.asarray(robot.home)
    assert np.all(home[~bounded] == 0.0)
    np.testing.assert_array_equal(
        home[bounded], 0.5 * (robot.q_min[bounded] + robot.q_max[bounded])
    )
