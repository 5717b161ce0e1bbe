"""Kinematics (eq. 1-10) against independent computations: finite differences, constraints."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.kinematics import MobileManipulator
from coordtool.core.plant import Plant
from coordtool.core.settings import PlantSettings
from coordtool.errors import BadConfigError
from coordtool.settings.robot import load_robot
from tests.support.kinematics import arc, fd_jacobian, pinv_command


def _random_states(robot: MobileManipulator, n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        base = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi)])
        q = rng.uniform(robot.q_min * 0.9, robot.q_max * 0.9)
        yield base, q


def _base_transform(base: np.ndarray) -> np.ndarray:
    c, s = np.cos(base[2]), np.sin(base[2])
    return np.array([[c, -s, 0, base[0]], [s, c, 0, base[1]], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _fk(robot: MobileManipulator, base: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Eq. 2 in numpy: T_world_base T_base_arm T_arm_ee (Pinocchio's forward kinematics)."""
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    T_arm_ee = data.oMf[model.getFrameId(robot.config.ee_frame)].homogeneous
    return _base_transform(base) @ robot.T_base_arm @ T_arm_ee


def test_the_controllers_jacobian_is_eq_10_by_finite_differences(robot):
    """The traditional command at its own reference (no pose error), without damping or
    secondary task, is J_m^+ twist (eq. 11-12): the pseudo-inverse of the J_m that the
    kernel forms, against the finite-difference J_m of numpy's FK, at 50 configurations."""
    rng = np.random.default_rng(5)
    worst = 0.0
    for base, q in _random_states(robot, 50):
        assert np.allclose(robot.fk(base, q), _fk(robot, base, q), atol=1e-12)
        twist = rng.normal(size=6)
        expected = np.linalg.pinv(fd_jacobian(robot, base, q, fk=partial(_fk, robot))) @ twist
        u = pinv_command(robot, base, q, twist)
        worst = max(worst, np.abs(u - expected).max() / max(1.0, np.abs(expected).max()))
    assert worst < 1e-5


def test_the_base_moves_along_its_heading(robot):
    """Eq. 4: xdot_b sin(theta) - ydot_b cos(theta) = 0 for any wheel speeds. Over a step
    along an exact arc the chord lies along the mean heading."""
    rng = np.random.default_rng(2)
    for base, _ in _random_states(robot, 20):
        plant = Plant(robot, PlantSettings(ideal=True), base, robot.home, 0.01, seed=0)
        u = np.zeros(robot.n_u)
        u[:2] = rng.normal(size=2)
        plant.step(u, False, False)
        dx, dy = plant.base[:2] - base[:2]
        mid = 0.5 * (base[2] + plant.base[2])
        assert abs(dx * np.sin(mid) - dy * np.cos(mid)) < 1e-15
        assert np.allclose(plant.base, arc(base, *(robot.J_bu @ u[:2]), 0.01), atol=1e-14)


def test_wheel_map_closed_form(robot):
    r, W = robot.wheel_radius, robot.track_width
    v, w = robot.J_bu @ np.array([1.0, 1.0])
    assert v == pytest.approx(r) and w == pytest.approx(0.0)
    v, w = robot.J_bu @ np.array([-1.0, 1.0])
    assert v == pytest.approx(0.0) and w == pytest.approx(2 * r / W)


def _manipulability(robot: MobileManipulator, q: np.ndarray) -> float:
    J = robot.arm(q).J_a
    return float(np.sqrt(np.linalg.det(J @ J.T)))


def test_manipulability_gradient_matches_finite_differences(robot):
    worst = 0.0
    for _, q in _random_states(robot, 30, seed=4):
        w, grad = robot.manipulability_gradient(robot.arm(q).J_a)
        assert w == pytest.approx(_manipulability(robot, q))
        h = 1e-6
        fd = np.array(
            [
                (_manipulability(robot, q + h * e) - _manipulability(robot, q - h * e)) / (2 * h)
                for e in np.eye(robot.n_joints)
            ]
        )
        worst = max(worst, np.abs(grad - fd).max())
    assert worst < 1e-6


def test_manipulability_gradient_is_zero_at_a_singularity(robot):
    J = np.zeros((6, 7))
    J[:5, :5] = np.eye(5)
    w, grad = robot.manipulability_gradient(J)
    assert w == 0.0 and not grad.any()


def test_fk_composes_base_mount_and_arm(robot):
    for base, q in _random_states(robot, 10, seed=6):
        assert np.allclose(robot.fk(base, q), _fk(robot, base, q), atol=1e-12)
    # the home posture has the end-effector in front of the robot, above the base
    T0 = robot.fk(np.zeros(3), robot.home)
    assert T0[0, 3] > 0.4 and T0[2, 3] > 0.6


def _write_robot(tmp_path: Path, **changes: str) -> Path:
    src = (Path(__file__).parents[2] / "coordtool/robots/msu.toml").read_text()
    urdf = Path(__file__).parents[2] / "coordtool/robots/msu_arm.urdf"
    src = src.replace('urdf = "msu_arm.urdf"', f'urdf = "{urdf}"')
    for old, new in changes.items():
        assert old in src.replace("_", " ") or old in src
        src = src.replace(old, new)
    path = tmp_path / "robot.toml"
    path.write_text(src)
    return path


def test_user_robot_file_loads_like_the_default(tmp_path, robot):
    other = load_robot(_write_robot(tmp_path))
    assert np.array_equal(other.fk(np.zeros(3), other.home), robot.fk(np.zeros(3), robot.home))
    assert np.array_equal(other.arm(other.home).J_a, robot.arm(robot.home).J_a)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('urdf = "', 'urdf = "/missing/', "does not exist"),
        ('ee_frame = "ee_link"', 'ee_frame = "gripper"', "'gripper' is not a frame"),
        ("wheel_radius_m = 0.2667", "wheel_radius_m = -0.2667", "wheel_radius_m = -0.2667"),
        ("home = [0.0, -1.0,", "home = [-1.0,", "home has 6 values"),
        ("[mount]", "[mount]\nshift = 1", "unknown key 'shift'"),
    ],
)
def test_wrong_robot_file_is_a_clear_error(tmp_path, old, new, message):
    with pytest.raises(BadConfigError, match=message):
        load_robot(_write_robot(tmp_path, **{old: new}))


def test_robot_file_that_is_not_toml(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text("name = \n")
    with pytest.raises(BadConfigError, match="not valid TOML"):
        load_robot(path)


def test_an_arm_beyond_the_kernels_joint_count_is_a_clear_error(tmp_path):
    """The compiled kernels hold the arm in fixed-size buffers (MAX_JOINTS joints)."""
    from coordtool.core.kinematics import MAX_JOINTS

    n = MAX_JOINTS + 1
    links = "".join(f'  <link name="l{i}"/>\n' for i in range(n + 1))
    joints = "".join(
        f'  <joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>'
        f'<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
        for i in range(n)
    )
    urdf = tmp_path / "long.urdf"
    urdf.write_text(f'<robot name="long">\n{links}{joints}</robot>\n')
    path = _write_robot(
        tmp_path,
        **{
            'ee_frame = "ee_link"': f'ee_frame = "l{n}"',
            "home = [0.0, -1.0, 0.0, -1.3, 0.0, -1.0, 0.0]": f"home = {[0.0] * n}",
        },
    )
    path.write_text(
        path.read_text().replace(
            str(Path(__file__).parents[2] / "coordtool/robots/msu_arm.urdf"), str(urdf)
        )
    )
    with pytest.raises(BadConfigError, match=f"{n} arm joints; at most {MAX_JOINTS}"):
        load_robot(path)


def test_manipulabilities_are_manipulability_row_by_row(robot):
    python = MobileManipulator(robot.config, robot.model, robot.urdf_text, compiled=False)
    q = np.array([q for _, q in _random_states(robot, 40, seed=7)])
    one_by_one = np.array([robot.manipulability(robot.arm(qk).J_a) for qk in q])
    # the same bits, compiled or through Pinocchio's Python API, and the closed form
    assert np.array_equal(robot.manipulabilities(q), one_by_one)
    assert np.allclose(python.manipulabilities(q), one_by_one, rtol=1e-12, atol=0)
    assert np.allclose(one_by_one, [_manipulability(robot, qk) for qk in q], rtol=1e-12)
    assert robot.manipulabilities(q[:0]).shape == (0,)
