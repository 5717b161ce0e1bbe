"""LinkPoses: the link transforms of many joint vectors at once, as Pinocchio gives them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coordtool.logs.link_poses import LinkPoses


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
