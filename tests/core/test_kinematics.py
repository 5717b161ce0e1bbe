"""Kinematics (eq. 1-10) against independent computations: finite differences, constraints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from coordtool.core.kinematics import MobileManipulator, base_transform, integrate_base
from coordtool.errors import BadConfigError
from coordtool.settings.robot import load_robot


def _random_states(robot: MobileManipulator, n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        base = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi)])
        q = rng.uniform(robot.q_min * 0.9, robot.q_max * 0.9)
        yield base, q


def _fd_twist(
    robot: MobileManipulator, base: np.ndarray, q: np.ndarray, u: np.ndarray, h: float = 1e-6
) -> np.ndarray:
    """End-effector twist of motor velocities u by central differences of fk along the motion.

    The base moves along its admissible arc (forward and backward in time), the arm by q +- u h;
    the angular part is the world-frame rotation vector of R(+h) R(-h)^T / 2h.
    """
    v, w = robot.J_bu @ u[:2]
    base_p, _ = integrate_base(base, 0.0, v, w, h)
    base_m, _ = integrate_base(base, 0.0, -v, -w, h)
    T_p = robot.fk(base_p, q + u[2:] * h)
    T_m = robot.fk(base_m, q - u[2:] * h)
    lin = (T_p[:3, 3] - T_m[:3, 3]) / (2 * h)
    ang = pin.log3(T_p[:3, :3] @ T_m[:3, :3].T) / (2 * h)
    return np.concatenate([lin, ang])


def test_jacobian_matches_central_differences_at_50_configurations(robot):
    worst = 0.0
    for base, q in _random_states(robot, 50):
        J = robot.jacobian(base, q)
        assert J.shape == (6, 9)
        for i in range(9):
            e = np.zeros(9)
            e[i] = 1.0
            worst = max(worst, np.abs(J[:, i] - _fd_twist(robot, base, q, e)).max())
    assert worst < 1e-6


def test_base_columns_never_move_the_base_sideways(robot):
    """Eq. 4: xdot_b sin(theta) - ydot_b cos(theta) = 0 for any wheel speeds."""
    rng = np.random.default_rng(2)
    for base, _ in _random_states(robot, 20):
        u_b = rng.normal(size=2)
        xdot, ydot, _ = robot.admissible_map(base[2]) @ robot.J_bu @ u_b
        assert abs(xdot * np.sin(base[2]) - ydot * np.cos(base[2])) < 1e-12


def test_jacobian_is_the_product_of_eq_10(robot):
    """J_m = [J_b J_b^adm J_b^u, J_a] with J_b from finite differences of fk in (x, y, theta)."""
    for base, q in _random_states(robot, 10, seed=3):
        h = 1e-6
        J_b = np.zeros((6, 3))
        for i in range(3):
            d = np.zeros(3)
            d[i] = h
            T_p, T_m = robot.fk(base + d, q), robot.fk(base - d, q)
            J_b[:3, i] = (T_p[:3, 3] - T_m[:3, 3]) / (2 * h)
            J_b[3:, i] = pin.log3(T_p[:3, :3] @ T_m[:3, :3].T) / (2 * h)
        assert np.abs(J_b - robot.base_jacobian(base, q)).max() < 1e-7
        J_m = robot.jacobian(base, q)
        assert np.abs(J_m[:, :2] - J_b @ robot.admissible_map(base[2]) @ robot.J_bu).max() < 1e-7


def test_wheel_map_closed_form(robot):
    r, W = robot.wheel_radius, robot.track_width
    v, w = robot.J_bu @ np.array([1.0, 1.0])
    assert v == pytest.approx(r) and w == pytest.approx(0.0)
    v, w = robot.J_bu @ np.array([-1.0, 1.0])
    assert v == pytest.approx(0.0) and w == pytest.approx(2 * r / W)


def test_manipulability_gradient_matches_finite_differences(robot):
    worst = 0.0
    for _, q in _random_states(robot, 30, seed=4):
        w, grad = robot.manipulability_gradient(robot.arm(q).J_a)
        assert w == pytest.approx(robot.manipulability(robot.arm(q).J_a))
        h = 1e-6
        fd = np.array(
            [
                (
                    robot.manipulability(robot.arm(q + h * e).J_a)
                    - robot.manipulability(robot.arm(q - h * e).J_a)
                )
                / (2 * h)
                for e in np.eye(robot.n_joints)
            ]
        )
        worst = max(worst, np.abs(grad - fd).max())
    assert worst < 1e-6


def test_integrate_base_is_the_exact_arc():
    """A constant (v, omega) for time t traces a circle of radius v / omega."""
    base, d = integrate_base(np.array([1.0, 2.0, 0.3]), 0.5, 0.4, 0.8, 2.0)
    r = 0.4 / 0.8
    centre = np.array([1.0, 2.0]) + r * np.array([-np.sin(0.3), np.cos(0.3)])
    assert np.linalg.norm(base[:2] - centre) == pytest.approx(r)
    assert base[2] == pytest.approx(0.3 + 1.6)
    assert d == pytest.approx(0.5 + 0.8)
    # many small steps agree with one big one
    b, dd = np.array([1.0, 2.0, 0.3]), 0.5
    for _ in range(1000):
        b, dd = integrate_base(b, dd, 0.4, 0.8, 0.002)
    assert np.abs(b - base).max() < 1e-9


def test_fk_composes_base_mount_and_arm(robot):
    base = np.array([0.5, -1.0, 0.7])
    T = robot.fk(base, robot.home)
    expected = base_transform(base) @ robot.T_base_arm @ robot.arm(robot.home).T_arm_ee
    assert np.allclose(T, expected)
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
    assert np.allclose(
        other.jacobian(np.zeros(3), other.home), robot.jacobian(np.zeros(3), robot.home)
    )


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
    from coordtool.kernels.control import MAX_JOINTS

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
