"""LinkPoses: the link transforms of many joint vectors at once, as Pinocchio gives them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.logs.link_poses import LinkPoses
from coordtool.logs.quaternions import quaternions_from_matrices


def test_batched_equals_pinocchio_per_step(robot) -> None:
    pairs = robot.arm_link_poses(robot.home)
    links = [(a, b) for a, b, _ in pairs if a != "arm_root"]
    q = robot.home + np.random.default_rng(0).uniform(-1.5, 1.5, (40, robot.n_joints))
    got = LinkPoses(robot.model, links)(q)
    assert got.shape == (40, len(links), 4, 4)
    for k in (0, 17, 39):
        expected = [T for a, _, T in robot.arm_link_poses(q[k]) if a != "arm_root"]
        np.testing.assert_allclose(got[k], np.array(expected), atol=1e-14)


_UNALIGNED = """<robot name="two">
  <link name="root"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="root"/><child link="a"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.2 0 0" rpy="0.1 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"""


def test_other_joints_fall_back_to_pinocchio() -> None:
    model = pin.buildModelFromXML(_UNALIGNED)
    assert model.joints[2].shortname() == "JointModelRevoluteUnaligned"
    q = np.random.default_rng(1).uniform(-2, 2, (5, 2))
    got = LinkPoses(model, [("root", "a"), ("a", "b")])(q)
    data = model.createData()
    ids = [model.getFrameId(n) for n in ("root", "a", "b")]
    for k in range(5):
        pin.framesForwardKinematics(model, data, q[k])
        root, a, b = (data.oMf[i] for i in ids)
        np.testing.assert_allclose(got[k, 0], (root.inverse() * a).homogeneous, atol=1e-14)
        np.testing.assert_allclose(got[k, 1], (a.inverse() * b).homogeneous, atol=1e-14)


def _same_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a . b| of unit quaternions: 1 where they are one rotation (q or -q)."""
    return np.abs(np.sum(a * b, axis=-1))


def test_vectors_equal_the_matrices_translation_and_quaternion(robot) -> None:
    pairs = [(a, b) for a, b, _ in robot.arm_link_poses(robot.home) if a != "arm_root"]
    poses = LinkPoses(robot.model, pairs)
    assert poses.linear is not None  # the msu arm: one axis-aligned joint per pair
    q = robot.home + np.random.default_rng(2).uniform(-3, 3, (500, robot.n_joints))
    got = poses.vectors(q)
    T = poses(q)
    expected = quaternions_from_matrices(T.reshape(-1, 4, 4)[:, :3, :3]).reshape(500, -1, 4)
    np.testing.assert_allclose(got[..., :3], T[..., :3, 3], atol=1e-14)
    np.testing.assert_allclose(_same_rotation(got[..., 3:], expected), 1.0, atol=1e-14)
    # Shepperd's sign, but where two of its choices tie (|y| == |z| for some of this arm's
    # links) rounding may pick either
    v2 = np.sort(expected[..., :3] ** 2, axis=-1)
    tie = (np.abs(3 * expected[..., 3] ** 2 - v2.sum(axis=-1)) < 1e-9) | (
        v2[..., 2] - v2[..., 1] < 1e-9
    )
    np.testing.assert_allclose(got[..., 3:][~tie], expected[~tie], atol=1e-14)
    for k in (0, 99, 499):
        links = [T_k for a, _, T_k in robot.arm_link_poses(q[k]) if a != "arm_root"]
        np.testing.assert_allclose(got[k, :, :3], np.array(links)[:, :3, 3], atol=1e-14)


def test_vectors_of_other_joints_fall_back_to_the_matrices() -> None:
    model = pin.buildModelFromXML(_UNALIGNED)
    poses = LinkPoses(model, [("root", "a"), ("a", "b")])
    assert poses.linear is None
    q = np.random.default_rng(3).uniform(-2, 2, (5, 2))
    T = poses(q)
    got = poses.vectors(q)
    quat = quaternions_from_matrices(T.reshape(-1, 4, 4)[:, :3, :3]).reshape(5, 2, 4)
    np.testing.assert_array_equal(got, np.concatenate([T[..., :3, 3], quat], axis=-1))


def test_vectors_of_pairs_across_two_joints_fall_back_to_the_matrices(robot) -> None:
    pairs = [("arm_link_1", "arm_link_3"), ("arm_link_7", "ee_link")]
    poses = LinkPoses(robot.model, pairs)
    assert poses.linear is None
    q = robot.home + np.random.default_rng(4).uniform(-1, 1, (7, robot.n_joints))
    T = poses(q)
    np.testing.assert_allclose(poses.vectors(q)[..., :3], T[..., :3, 3], atol=0)
