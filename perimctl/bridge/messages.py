# mypy: disable-error-code="type-arg,valid-type,assignment"
# (the annotations are Cyclone DDS's IDL type language: sequence[T], array[T, n])
"""The ROS 2 messages of the bridge as IDL structs for Cyclone DDS (no ROS installation).

ROS 2 maps a message ``pkg/msg/Name`` to the DDS type ``pkg::msg::dds_::Name_`` and a
topic ``/a/b`` to the DDS topic ``rt/a/b`` (the ``rt`` prefix marks ROS topics; see the
ROS 2 design article "Topic and Service name mapping to DDS" and ``rmw_dds_common``).
The payload is plain (XCDR1) little-endian CDR with the 4-byte encapsulation header
``00 01 00 00``, exactly as ``rmw_cyclonedds_cpp`` and ``rmw_fastrtps_cpp`` write it, so
an ordinary ROS 2 node subscribes to what the bridge publishes and vice versa. The field
layouts follow the ROS 2 Humble and Jazzy definitions (identical on the wire for every
message here); ``tests/test_bridge_messages.py`` checks every type byte for byte against
the ``rosbags`` type store of both distributions.

Examples
--------
>>> from perimctl.bridge.messages import Twist, Vector3, ros_topic, dds_type_name
>>> ros_topic("/red/cmd_vel"), dds_type_name(Twist)
('rt/red/cmd_vel', 'geometry_msgs::msg::dds_::Twist_')
>>> Twist(Vector3(0.5, 0.0, 0.0), Vector3(0.0, 0.0, 0.1)).serialize()[:4].hex()
'00010000'
"""

from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32

__all__ = [
    "ROS_MESSAGES",
    "ColorRGBA",
    "CompressedImage",
    "Duration",
    "Header",
    "Marker",
    "MarkerArray",
    "MeshFile",
    "Odometry",
    "Point",
    "Point32",
    "Polygon",
    "PolygonStamped",
    "Pose",
    "PoseWithCovariance",
    "Quaternion",
    "String",
    "Time",
    "Twist",
    "TwistStamped",
    "TwistWithCovariance",
    "UVCoordinate",
    "Vector3",
    "dds_type_name",
    "ros_topic",
]


def _t(ros: str) -> str:
    pkg, _, name = ros.split("/")
    return f"{pkg}::msg::dds_::{name}_"


@dataclass
class Time(IdlStruct, typename=_t("builtin_interfaces/msg/Time")):
    """``builtin_interfaces/msg/Time``."""

    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Duration(IdlStruct, typename=_t("builtin_interfaces/msg/Duration")):
    """``builtin_interfaces/msg/Duration``."""

    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename=_t("std_msgs/msg/Header")):
    """``std_msgs/msg/Header``."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename=_t("std_msgs/msg/String")):
    """``std_msgs/msg/String``."""

    data: str = ""


@dataclass
class ColorRGBA(IdlStruct, typename=_t("std_msgs/msg/ColorRGBA")):
    """``std_msgs/msg/ColorRGBA``."""

    r: float32 = 0.0
    g: float32 = 0.0
    b: float32 = 0.0
    a: float32 = 0.0


@dataclass
class Point(IdlStruct, typename=_t("geometry_msgs/msg/Point")):
    """``geometry_msgs/msg/Point``."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point32(IdlStruct, typename=_t("geometry_msgs/msg/Point32")):
    """``geometry_msgs/msg/Point32``."""

    x: float32 = 0.0
    y: float32 = 0.0
    z: float32 = 0.0


@dataclass
class Vector3(IdlStruct, typename=_t("geometry_msgs/msg/Vector3")):
    """``geometry_msgs/msg/Vector3``."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename=_t("geometry_msgs/msg/Quaternion")):
    """``geometry_msgs/msg/Quaternion`` (identity by default, as in ROS)."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename=_t("geometry_msgs/msg/Pose")):
    """``geometry_msgs/msg/Pose``."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename=_t("geometry_msgs/msg/PoseWithCovariance")):
    """``geometry_msgs/msg/PoseWithCovariance`` (row-major 6x6 covariance)."""

    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename=_t("geometry_msgs/msg/Twist")):
    """``geometry_msgs/msg/Twist``."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistStamped(IdlStruct, typename=_t("geometry_msgs/msg/TwistStamped")):
    """``geometry_msgs/msg/TwistStamped``."""

    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class TwistWithCovariance(IdlStruct, typename=_t("geometry_msgs/msg/TwistWithCovariance")):
    """``geometry_msgs/msg/TwistWithCovariance``."""

    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename=_t("nav_msgs/msg/Odometry")):
    """``nav_msgs/msg/Odometry``."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Polygon(IdlStruct, typename=_t("geometry_msgs/msg/Polygon")):
    """``geometry_msgs/msg/Polygon``."""

    points: sequence[Point32] = field(default_factory=list)


@dataclass
class PolygonStamped(IdlStruct, typename=_t("geometry_msgs/msg/PolygonStamped")):
    """``geometry_msgs/msg/PolygonStamped``: one perimeter's knot samples, in order."""

    header: Header = field(default_factory=Header)
    polygon: Polygon = field(default_factory=Polygon)


@dataclass
class CompressedImage(IdlStruct, typename=_t("sensor_msgs/msg/CompressedImage")):
    """``sensor_msgs/msg/CompressedImage`` (a field of :class:`Marker`)."""

    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class UVCoordinate(IdlStruct, typename=_t("visualization_msgs/msg/UVCoordinate")):
    """``visualization_msgs/msg/UVCoordinate`` (a field of :class:`Marker`)."""

    u: float32 = 0.0
    v: float32 = 0.0


@dataclass
class MeshFile(IdlStruct, typename=_t("visualization_msgs/msg/MeshFile")):
    """``visualization_msgs/msg/MeshFile`` (a field of :class:`Marker`)."""

    filename: str = ""
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class Marker(IdlStruct, typename=_t("visualization_msgs/msg/Marker")):
    """``visualization_msgs/msg/Marker`` (the bridge draws ``LINE_STRIP`` and text markers)."""

    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: sequence[Point] = field(default_factory=list)
    colors: sequence[ColorRGBA] = field(default_factory=list)
    texture_resource: str = ""
    texture: CompressedImage = field(default_factory=CompressedImage)
    uv_coordinates: sequence[UVCoordinate] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = field(default_factory=MeshFile)
    mesh_use_embedded_materials: bool = False

    LINE_STRIP = 4
    TEXT_VIEW_FACING = 9
    ADD = 0
    DELETEALL = 3


@dataclass
class MarkerArray(IdlStruct, typename=_t("visualization_msgs/msg/MarkerArray")):
    """``visualization_msgs/msg/MarkerArray``."""

    markers: sequence[Marker] = field(default_factory=list)


#: ROS 2 name (``pkg/msg/Name``) of every message type the bridge uses.
ROS_MESSAGES: dict[str, type[IdlStruct]] = {
    "builtin_interfaces/msg/Time": Time,
    "builtin_interfaces/msg/Duration": Duration,
    "std_msgs/msg/Header": Header,
    "std_msgs/msg/String": String,
    "std_msgs/msg/ColorRGBA": ColorRGBA,
    "geometry_msgs/msg/Point": Point,
    "geometry_msgs/msg/Point32": Point32,
    "geometry_msgs/msg/Vector3": Vector3,
    "geometry_msgs/msg/Quaternion": Quaternion,
    "geometry_msgs/msg/Pose": Pose,
    "geometry_msgs/msg/PoseWithCovariance": PoseWithCovariance,
    "geometry_msgs/msg/Twist": Twist,
    "geometry_msgs/msg/TwistStamped": TwistStamped,
    "geometry_msgs/msg/TwistWithCovariance": TwistWithCovariance,
    "geometry_msgs/msg/Polygon": Polygon,
    "geometry_msgs/msg/PolygonStamped": PolygonStamped,
    "nav_msgs/msg/Odometry": Odometry,
    "sensor_msgs/msg/CompressedImage": CompressedImage,
    "visualization_msgs/msg/UVCoordinate": UVCoordinate,
    "visualization_msgs/msg/MeshFile": MeshFile,
    "visualization_msgs/msg/Marker": Marker,
    "visualization_msgs/msg/MarkerArray": MarkerArray,
}


def dds_type_name(cls: type[IdlStruct]) -> str:
    """The DDS type name of a message class (``pkg::msg::dds_::Name_``)."""
    return str(cls.__idl_typename__)


def ros_topic(name: str) -> str:
    """The DDS topic of the ROS 2 topic ``name`` (``/a/b`` -> ``rt/a/b``)."""
    return "rt/" + name.lstrip("/")
