"""The ros2msg definitions of the types coordtool writes, as rosbags' ROS 2 store gives them.

Held as text so that writing a run's log imports no type store (rosbags.typesys and its
store of every ROS 2 type cost a simulation ~50 ms of CPU); tests/logs/test_msgdefs.py
checks each against rosbags' generate_msgdef.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["MESSAGE_DEFINITIONS"]

_SEPARATOR = "=" * 80

_FIELDS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    "geometry_msgs/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    "geometry_msgs/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
    "geometry_msgs/Transform": (
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"
    ),
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"
    ),
}
"""Each dependency's own fields, one definition per type."""

_HEADER = ("std_msgs/Header", "builtin_interfaces/Time")
_POSE = ("geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion")


def _definition(fields: str, *dependencies: str) -> str:
    """A type's fields, then each dependency's (in rosbags' depth-first order) after a rule."""
    return fields + "".join(f"{_SEPARATOR}\nMSG: {d}\n{_FIELDS[d]}" for d in dependencies)


MESSAGE_DEFINITIONS = MappingProxyType(
    {
        "geometry_msgs/msg/Twist": _definition(
            _FIELDS["geometry_msgs/Twist"], "geometry_msgs/Vector3"
        ),
        "geometry_msgs/msg/PoseStamped": _definition(
            "std_msgs/Header header\ngeometry_msgs/Pose pose\n", *_HEADER, *_POSE
        ),
        "nav_msgs/msg/Odometry": _definition(
            "std_msgs/Header header\n"
            "string child_frame_id\n"
            "geometry_msgs/PoseWithCovariance pose\n"
            "geometry_msgs/TwistWithCovariance twist\n",
            *_HEADER,
            "geometry_msgs/PoseWithCovariance",
            *_POSE,
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ),
        "sensor_msgs/msg/JointState": _definition(
            "std_msgs/Header header\n"
            "string[] name\n"
            "float64[] position\n"
            "float64[] velocity\n"
            "float64[] effort\n",
            *_HEADER,
        ),
        "sensor_msgs/msg/Joy": _definition(
            "std_msgs/Header header\nfloat32[] axes\nint32[] buttons\n", *_HEADER
        ),
        "std_msgs/msg/String": _definition("string data\n"),
        "tf2_msgs/msg/TFMessage": _definition(
            "geometry_msgs/TransformStamped[] transforms\n",
            "geometry_msgs/TransformStamped",
            *_HEADER,
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3",
            "geometry_msgs/Quaternion",
        ),
    }
)
"""Message type (e.g. "nav_msgs/msg/Odometry") -> its ros2msg text, dependencies included."""
