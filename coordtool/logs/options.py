"""How to read a log: the robot's joint names, topic choices, the time source (ReadOptions)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from coordtool.errors import BadConfigError
from coordtool.logs.decoders import JoyScale
from coordtool.logs.series import TimeSource
from coordtool.logs.timing import TIME_OPTION
from coordtool.logs.topics import ROLE_OPTIONS, BaseFrom, Role

if TYPE_CHECKING:
    from coordtool.core.kinematics import MobileManipulator

__all__ = ["DEFAULT_ARM_JOINTS", "DEFAULT_BASE_FRAME", "DEFAULT_WHEEL_JOINTS", "ReadOptions"]

# The shipped "msu" robot's joints (coordtool/robots/msu.toml and its URDF).
DEFAULT_ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 8))
DEFAULT_WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")
DEFAULT_BASE_FRAME = "base_link"  # the usual name of a ROS robot's base frame


_LABELLED = (TIME_OPTION, "base_from", "base_frame")  # the fields option_labels may name


@dataclass(frozen=True, slots=True)
class ReadOptions:
    """How to read a log.

    Attributes:
        arm_joint_names: the robot's arm joints, in its order; matched by name in messages.
        wheel_joint_names: the left and right wheel joints; optional in the log.
        twist_topic: spaceball topic to use instead of the automatic choice.
        joints_topic: JointState topic to use instead of the automatic choice.
        wheels_topic: JointState topic of the wheels, when not the joints topic.
        odom_topic: Odometry (or /tf) topic to use instead of the automatic choice.
        ee_pose_topic: PoseStamped topic of the measured end-effector pose.
        time_source: HEADER decides per topic (header stamps unless all zero); LOG forces
            log times.
        joy_scale: scale of spacenav Joy axes to a twist.
        base_frame: child frame of the base in /tf (the base pose from /tf: ``base_from``
            TF, or AUTO without odometry), e.g. ``perceptive/base_link`` in coordtool's
            own logs; a log without it is an error naming the frames it has. None:
            DEFAULT_BASE_FRAME, whose absence only leaves the base pose to the next source.
        joint_map: (log name, URDF name) pairs for a log whose joints are named otherwise.
        base_from: odometry, /tf or the wheel joints; AUTO takes the first the log has.
        labels: (role, text) pairs: how messages name what chooses a role's topic, where
            not by its field (ROLE_OPTIONS), e.g. the command line's flags.
        option_labels: (field, text) pairs: the same for the fields ``time_source``,
            ``base_from`` and ``base_frame`` (e.g. ``("time_source", "--time")``); named by
            the field if absent.
    """

    arm_joint_names: tuple[str, ...] = DEFAULT_ARM_JOINTS
    wheel_joint_names: tuple[str, ...] = DEFAULT_WHEEL_JOINTS
    twist_topic: str | None = None
    joints_topic: str | None = None
    wheels_topic: str | None = None
    odom_topic: str | None = None
    ee_pose_topic: str | None = None
    time_source: TimeSource = TimeSource.HEADER
    joy_scale: JoyScale = field(default_factory=JoyScale)
    base_frame: str | None = None
    joint_map: tuple[tuple[str, str], ...] = ()
    base_from: BaseFrom = BaseFrom.AUTO
    labels: tuple[tuple[Role, str], ...] = ()
    option_labels: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        for name, _ in self.option_labels:
            if name not in _LABELLED:
                raise BadConfigError(
                    f"option_labels: {name!r}; expected one of {', '.join(_LABELLED)}"
                )
        if self.base_frame is not None and not self.base_frame.strip("/").strip():
            raise BadConfigError(
                f"{self.option_label('base_frame')} {self.base_frame!r}: expected a frame "
                f"name such as {DEFAULT_BASE_FRAME}"
            )
        known = (*self.arm_joint_names, *self.wheel_joint_names)
        taken: dict[str, str] = {}
        for log_name, urdf_name in self.joint_map:
            if urdf_name not in known:
                raise BadConfigError(
                    f"joint map {log_name}={urdf_name}: {urdf_name} is no joint of the robot; "
                    f"its joints are {', '.join(known)}"
                )
            if urdf_name in taken and taken[urdf_name] != log_name:
                raise BadConfigError(
                    f"joint map {log_name}={urdf_name}: {taken[urdf_name]} is mapped to "
                    f"{urdf_name} already"
                )
            taken[urdf_name] = log_name

    @property
    def tf_base_frame(self) -> str:
        """The base's child frame in /tf: base_frame, else DEFAULT_BASE_FRAME."""
        return DEFAULT_BASE_FRAME if self.base_frame is None else self.base_frame

    @property
    def renames(self) -> dict[str, str]:
        """{log name: URDF name} of the joint map."""
        return dict(self.joint_map)

    @classmethod
    def for_robot(cls, robot: MobileManipulator, **overrides: object) -> ReadOptions:
        """Options naming a robot's arm and wheel joints; keyword overrides for the rest.

        A ``joint_map`` override (the command line's) extends and overrides the robot
        TOML's [joint_map].
        """
        joint_map = dict(robot.config.joint_map)
        joint_map.update(dict(overrides.pop("joint_map", ())))  # type: ignore[call-overload]
        return cls(
            arm_joint_names=tuple(robot.joint_names),
            wheel_joint_names=tuple(robot.wheel_joint_names),
            joint_map=tuple(joint_map.items()),
            **overrides,  # type: ignore[arg-type]
        )

    def option_label(self, name: str) -> str:
        """How messages name the field ``name`` (time_source, base_from): its label or itself."""
        return dict(self.option_labels).get(name, name)

    def label(self, role: Role) -> str:
        """How messages name what chooses the topic of a role (labels, else its field)."""
        return dict(self.labels).get(role, ROLE_OPTIONS[role])

    def override(self, role: Role) -> str | None:
        """The user's topic for a role, if any."""
        return {
            Role.COMMANDS: self.twist_topic,
            Role.JOINTS: self.joints_topic,
            Role.WHEELS: self.wheels_topic,
            Role.BASE: self.odom_topic,
            Role.EE_POSE: self.ee_pose_topic,
        }[role]
