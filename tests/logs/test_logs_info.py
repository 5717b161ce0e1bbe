"""describe_log and `coordtool info` on coordtool's own logs and on third-party logs."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordtool.app.flags import ROLE_FLAGS
from coordtool.logs import LogFormat, ReadOptions, Role
from coordtool.logs.info import describe_log
from tests.support.cli import run_cli
from tests.support.data import THIRD_PARTY

THIRD_PARTY_LOGS = (
    "example.bag",
    "fake_joint_state.bag",
    "out.bag",
    "tilt_laser.bag",
    "rosbag2_test",
)


def test_own_log_is_ready_for_replay(run_log: Path) -> None:
    summary = describe_log(run_log)
    assert summary.format is LogFormat.MCAP
    assert summary.replay_ready, summary.missing
    assert summary.choice(Role.COMMANDS).topic == "/spacenav/twist"
    assert summary.choice(Role.JOINTS).topic == "/perceptive/joint_states"
    assert summary.choice(Role.BASE).topic == "/perceptive/odom"
    by_name = {t.name: t for t in summary.topics}
    assert by_name["/perceptive/joint_states"].rate_hz == pytest.approx(100.0)
    assert by_name["/spacenav/twist"].rate_hz == pytest.approx(50.0, rel=1e-3)
    assert summary.duration_s == pytest.approx(1.99)


def test_override_is_reported(run_log: Path) -> None:
    summary = describe_log(run_log, ReadOptions(joints_topic="/traditional/joint_states"))
    assert summary.choice(Role.JOINTS).topic == "/traditional/joint_states"
    assert summary.choice(Role.JOINTS).reason == "chosen with joints_topic"  # the field
    flags = ReadOptions(joints_topic="/traditional/joint_states", labels=ROLE_FLAGS)
    assert describe_log(run_log, flags).choice(Role.JOINTS).reason == "chosen with --joints-topic"


def test_joint_names_of_another_robot_are_missing(tmp_path: Path) -> None:
    summary = describe_log(THIRD_PARTY / "fake_joint_state.bag")
    assert summary.choice(Role.JOINTS).topic == "/fake_joints_state"
    assert any("joint_0" in m and "arm_joint_1" in m for m in summary.missing)
    other = ReadOptions(arm_joint_names=tuple(f"joint_{i}" for i in range(6)))
    assert not any(
        "arm joints" in m for m in describe_log(THIRD_PARTY / "fake_joint_state.bag", other).missing
    )


def test_ambiguous_commands_name_the_flag() -> None:
    summary = describe_log(THIRD_PARTY / "example.bag")
    reason = summary.choice(Role.COMMANDS).reason
    assert "/turtle1/cmd_vel" in reason and "/turtle2/cmd_vel" in reason and "twist_topic" in reason
    assert any("base_link" in m and "turtle1" in m for m in summary.missing)


def test_bag_without_definitions_uses_the_default_typestore() -> None:
    summary = describe_log(THIRD_PARTY / "rosbag2_test")
    assert summary.format is LogFormat.ROS2_BAG
    assert summary.message_count == 4695
    assert summary.choice(Role.EE_POSE).topic == "/pose"


@pytest.mark.parametrize("name", THIRD_PARTY_LOGS)
def test_cli_info_on_third_party_logs(name: str) -> None:
    result = run_cli("info", THIRD_PARTY / name, in_process=True)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    summary = describe_log(THIRD_PARTY / name)
    for topic in summary.topics:
        assert topic.name in result.stdout
    assert "coordtool uses" in result.stdout
    assert "missing for replay: commands" in result.stdout or name == "tilt_laser.bag"


def test_cli_info_on_own_log(run_log: Path) -> None:
    result = run_cli("info", run_log)
    assert result.returncode == 0, result.stderr
    assert "/perceptive/joint_states" in result.stdout
    assert "replay: everything it needs is here" in result.stdout
