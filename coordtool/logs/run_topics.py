"""The topics of a coordtool run log (log.mcap, a recording), with their message types."""

from __future__ import annotations

import math

from coordtool.errors import BadConfigError

__all__ = [
    "CONTROLLER_TOPICS",
    "DEFAULT_TF_RATE_HZ",
    "JOY_TOPIC",
    "MIN_TF_RATE_HZ",
    "ROBOT_DESCRIPTION_TOPIC",
    "TF_STATIC_TOPIC",
    "TF_TOPIC",
    "TWIST_TOPIC",
    "check_tf_rate",
    "controller_topic",
    "run_topics",
]

ROBOT_DESCRIPTION_TOPIC = "/robot_description"
TWIST_TOPIC = "/spacenav/twist"
JOY_TOPIC = "/spacenav/joy"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
DEFAULT_TF_RATE_HZ = 20.0
"""The most /tf messages a second per controller: robot_state_publisher's ROS 2 default."""
MIN_TF_RATE_HZ = 1e-9
"""The least --tf-rate: its period, 1e18 ns (~32 years), fits the writer's int64 nanoseconds
(2^63 ns is ~292 years; a rate below ~1.1e-10 Hz would overflow them)."""


def check_tf_rate(rate_hz: float) -> None:
    """``--tf-rate``'s rule: a finite number of Hz, at least MIN_TF_RATE_HZ.

    Raises:
        BadConfigError: naming the flag and the value.
    """
    if not (math.isfinite(rate_hz) and rate_hz >= MIN_TF_RATE_HZ):
        raise BadConfigError(
            f"--tf-rate {rate_hz}: expected a positive number of Hz, at least {MIN_TF_RATE_HZ:g}"
        )


CONTROLLER_TOPICS: tuple[tuple[str, str], ...] = (
    ("joint_states", "sensor_msgs/msg/JointState"),
    ("odom", "nav_msgs/msg/Odometry"),
    ("ee_pose", "geometry_msgs/msg/PoseStamped"),
    ("ee_pose_desired", "geometry_msgs/msg/PoseStamped"),
)
"""Each controller's topics below its namespace, in the order of a step's messages."""


def controller_topic(controller: str, leaf: str) -> str:
    """A controller's topic, e.g. ``/perceptive/odom``."""
    return f"/{controller}/{leaf}"


def run_topics(controllers: tuple[str, ...], joy: bool = False) -> list[tuple[str, str]]:
    """(topic, type) of every channel of a run log, in the order they are registered.

    Args:
        controllers: the controllers' names (namespaces), in file order.
        joy: whether the log holds the device's sensor_msgs/Joy (a live recording).
    """
    out = [
        (ROBOT_DESCRIPTION_TOPIC, "std_msgs/msg/String"),
        (TWIST_TOPIC, "geometry_msgs/msg/Twist"),
    ]
    if joy:
        out.append((JOY_TOPIC, "sensor_msgs/msg/Joy"))
    for name in controllers:
        out += [(controller_topic(name, leaf), msgtype) for leaf, msgtype in CONTROLLER_TOPICS]
    return [*out, (TF_TOPIC, "tf2_msgs/msg/TFMessage"), (TF_STATIC_TOPIC, "tf2_msgs/msg/TFMessage")]
