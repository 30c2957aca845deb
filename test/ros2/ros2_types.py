# SPDX-License-Identifier: BSD-3-Clause
"""The ROS 2 messages hcd publishes, declared for a plain DDS subscriber (PyPI `cyclonedds`)
by their ROS 2 DDS names: type pkg/msg/Type is pkg::msg::dds_::Type_, fields in the order
of the .msg definitions in msg/. Written independently of hcd's ros2_msgs.idl."""
from dataclasses import dataclass

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, byte, float32, float64, int32, sequence, uint32


def dds_name(ros_type):
    """geometry_msgs/msg/PoseStamped -> geometry_msgs::msg::dds_::PoseStamped_"""
    pkg, _, name = ros_type.split('/')
    return f'{pkg}::msg::dds_::{name}_'


@dataclass
class Time(IdlStruct, typename=dds_name('builtin_interfaces/msg/Time')):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename=dds_name('std_msgs/msg/Header')):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename=dds_name('geometry_msgs/msg/Point')):
    x: float64
    y: float64
    z: float64


@dataclass
class Vector3(IdlStruct, typename=dds_name('geometry_msgs/msg/Vector3')):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename=dds_name('geometry_msgs/msg/Quaternion')):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename=dds_name('geometry_msgs/msg/Pose')):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename=dds_name('geometry_msgs/msg/PoseStamped')):
    header: Header
    pose: Pose


@dataclass
class PoseWithCovariance(IdlStruct, typename=dds_name('geometry_msgs/msg/PoseWithCovariance')):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class PoseWithCovarianceStamped(IdlStruct, typename=dds_name('geometry_msgs/msg/PoseWithCovarianceStamped')):
    header: Header
    pose: PoseWithCovariance


@dataclass
class Twist(IdlStruct, typename=dds_name('geometry_msgs/msg/Twist')):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistStamped(IdlStruct, typename=dds_name('geometry_msgs/msg/TwistStamped')):
    header: Header
    twist: Twist


@dataclass
class Transform(IdlStruct, typename=dds_name('geometry_msgs/msg/Transform')):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename=dds_name('geometry_msgs/msg/TransformStamped')):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename=dds_name('tf2_msgs/msg/TFMessage')):
    transforms: sequence[TransformStamped]


@dataclass
class Joy(IdlStruct, typename=dds_name('sensor_msgs/msg/Joy')):
    header: Header
    axes: sequence[float32]
    buttons: sequence[int32]


@dataclass
class KeyValue(IdlStruct, typename=dds_name('diagnostic_msgs/msg/KeyValue')):
    key: str
    value: str


@dataclass
class DiagnosticStatus(IdlStruct, typename=dds_name('diagnostic_msgs/msg/DiagnosticStatus')):
    level: byte
    name: str
    message: str
    hardware_id: str
    values: sequence[KeyValue]


@dataclass
class DiagnosticArray(IdlStruct, typename=dds_name('diagnostic_msgs/msg/DiagnosticArray')):
    header: Header
    status: sequence[DiagnosticStatus]


@dataclass
class WronglyNamedPose(IdlStruct, typename='geometry_msgs::msg::PoseStamped'):
    """PoseStamped's layout under the ROS 1 style name, which ROS 2 does not use."""
    header: Header
    pose: Pose


# ROS topic (under the namespace, or absolute), ROS type, Python type, reliable.
TOPICS = [
    ('pose', 'geometry_msgs/msg/PoseStamped', PoseStamped, False),
    ('pose_with_covariance', 'geometry_msgs/msg/PoseWithCovarianceStamped', PoseWithCovarianceStamped, False),
    ('twist', 'geometry_msgs/msg/TwistStamped', TwistStamped, False),
    ('joy', 'sensor_msgs/msg/Joy', Joy, False),
    ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', DiagnosticArray, True),
]
TF_TOPIC = ('/tf', 'tf2_msgs/msg/TFMessage', TFMessage, True)
