"""ROS 2 message definitions (Humble) as MCAP schema text, so that a bag can be written without a ROS install.

A ROS 2 bag stores each channel's schema as the ``.msg`` text of its type followed by the text of every type it
uses, each introduced by a line of 80 ``=`` and ``MSG: package/Type`` (the ``ros2msg`` schema encoding). The texts
below are the field lists of ``common_interfaces`` / ``rcl_interfaces`` at ROS 2 Humble, without comments.
"""

from __future__ import annotations

_SEPARATOR = "=" * 80

_TIME = "int32 sec\nuint32 nanosec"
_DURATION = "int32 sec\nuint32 nanosec"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id"
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z"
_POINT = "float64 x\nfloat64 y\nfloat64 z"
_QUATERNION = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1"
_POSE = "Point position\nQuaternion orientation"
_TRANSFORM = "Vector3 translation\nQuaternion rotation"
_TRANSFORM_STAMPED = "std_msgs/Header header\nstring child_frame_id\nTransform transform"
_POSE_STAMPED = "std_msgs/Header header\nPose pose"
_JOINT_STATE = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort"
_TF_MESSAGE = "geometry_msgs/TransformStamped[] transforms"
_COLOR_RGBA = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a"
_COMPRESSED_IMAGE = "std_msgs/Header header\nstring format\nuint8[] data"
_UV_COORDINATE = "float32 u\nfloat32 v"
_MESH_FILE = "string filename\nuint8[] data"
_MARKER = """int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
std_msgs/Header header
string ns
int32 id
int32 type
int32 action
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
std_msgs/ColorRGBA color
builtin_interfaces/Duration lifetime
bool frame_locked
geometry_msgs/Point[] points
std_msgs/ColorRGBA[] colors
string texture_resource
sensor_msgs/CompressedImage texture
UVCoordinate[] uv_coordinates
string text
string mesh_resource
MeshFile mesh_file
bool mesh_use_embedded_materials"""
_MARKER_ARRAY = "Marker[] markers"

#: package/Type -> the type's own field list
_DEFINITIONS: dict[str, str] = {
    "builtin_interfaces/Time": _TIME,
    "builtin_interfaces/Duration": _DURATION,
    "std_msgs/Header": _HEADER,
    "std_msgs/ColorRGBA": _COLOR_RGBA,
    "geometry_msgs/Vector3": _VECTOR3,
    "geometry_msgs/Point": _POINT,
    "geometry_msgs/Quaternion": _QUATERNION,
    "geometry_msgs/Pose": _POSE,
    "geometry_msgs/Transform": _TRANSFORM,
    "geometry_msgs/TransformStamped": _TRANSFORM_STAMPED,
    "geometry_msgs/PoseStamped": _POSE_STAMPED,
    "sensor_msgs/JointState": _JOINT_STATE,
    "sensor_msgs/CompressedImage": _COMPRESSED_IMAGE,
    "tf2_msgs/TFMessage": _TF_MESSAGE,
    "visualization_msgs/UVCoordinate": _UV_COORDINATE,
    "visualization_msgs/MeshFile": _MESH_FILE,
    "visualization_msgs/Marker": _MARKER,
    "visualization_msgs/MarkerArray": _MARKER_ARRAY,
}

#: package/Type -> the types its fields use, depth first (what follows it in the schema text)
_DEPENDENCIES: dict[str, tuple[str, ...]] = {
    "sensor_msgs/JointState": ("std_msgs/Header", "builtin_interfaces/Time"),
    "tf2_msgs/TFMessage": (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3",
        "geometry_msgs/Quaternion",
    ),
    "geometry_msgs/PoseStamped": (
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
    ),
    "visualization_msgs/MarkerArray": (
        "visualization_msgs/Marker",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
        "std_msgs/ColorRGBA",
        "builtin_interfaces/Duration",
        "sensor_msgs/CompressedImage",
        "visualization_msgs/UVCoordinate",
        "visualization_msgs/MeshFile",
    ),
}

JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"

#: Marker.type values used by the export
MARKER_CUBE, MARKER_SPHERE, MARKER_CYLINDER, MARKER_LINE_STRIP = 1, 2, 3, 4
#: Marker.action values
MARKER_ADD, MARKER_DELETEALL = 0, 3


def schema_text(datatype: str) -> str:
    """The MCAP ``ros2msg`` schema of ``datatype`` (e.g. ``"sensor_msgs/msg/JointState"``).

    Raises:
        KeyError: ``datatype`` is not one of the types the export writes.
    """
    short = datatype.replace("/msg/", "/")
    parts = [_DEFINITIONS[short]]
    for dep in _DEPENDENCIES.get(short, ()):
        parts.append(f"{_SEPARATOR}\nMSG: {dep}\n{_DEFINITIONS[dep]}")
    return "\n".join(parts) + "\n"
