"""ROS 2 message definitions (``ros2msg`` text, dependencies appended) for the logs we write.

Standard types are the ROS 2 Humble definitions (as ``rosbags`` generates them); the project's own
types live in the ``vinet_msgs`` package. Writers register these with ``mcap_ros2``; readers get
them from each log's schema records, so third-party tools (``rosbags``, Foxglove) decode them too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = [
    "MSGDEFS",
    "SRVDEFS",
    "TERRAIN_PREDICTION",
    "TRACK_PWM",
    "odometry",
    "ros_header",
    "ros_stamp",
    "yaw_quaternion",
]


COMPRESSED_IMAGE = """\
std_msgs/Header header
string format
uint8[] data
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

IMAGE = """\
std_msgs/Header header
uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

CAMERA_INFO = """\
std_msgs/Header header
uint32 height
uint32 width
string distortion_model
float64[] d
float64[9] k
float64[9] r
float64[12] p
uint32 binning_x
uint32 binning_y
sensor_msgs/RegionOfInterest roi
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: sensor_msgs/RegionOfInterest
uint32 x_offset
uint32 y_offset
uint32 height
uint32 width
bool do_rectify
"""

IMU = """\
std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""

TF_MESSAGE = """\
geometry_msgs/TransformStamped[] transforms
================================================================================
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
geometry_msgs/Transform transform
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Transform
geometry_msgs/Vector3 translation
geometry_msgs/Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
"""

TWIST = """\
geometry_msgs/Vector3 linear
geometry_msgs/Vector3 angular
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""

ODOMETRY = """\
std_msgs/Header header
string child_frame_id
geometry_msgs/PoseWithCovariance pose
geometry_msgs/TwistWithCovariance twist
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/PoseWithCovariance
geometry_msgs/Pose pose
float64[36] covariance
================================================================================
MSG: geometry_msgs/Pose
geometry_msgs/Point position
geometry_msgs/Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
================================================================================
MSG: geometry_msgs/TwistWithCovariance
geometry_msgs/Twist twist
float64[36] covariance
================================================================================
MSG: geometry_msgs/Twist
geometry_msgs/Vector3 linear
geometry_msgs/Vector3 angular
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""

PATH = """\
std_msgs/Header header
geometry_msgs/PoseStamped[] poses
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/PoseStamped
std_msgs/Header header
geometry_msgs/Pose pose
================================================================================
MSG: geometry_msgs/Pose
geometry_msgs/Point position
geometry_msgs/Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
"""

STRING = """\
string data
"""

_HEADER_DEPS = """\
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

# Per-track motor command. Convention: signed duty cycle in [-1, 1] per track; +1 drives that
# track forward at full voltage, 0 is no voltage. (The paper's S in [0, 1]^m is |duty| with the
# sign as direction; we keep the sign so reversing is one number.)
TRACK_PWM = (
    """\
std_msgs/Header header
float32 left
float32 right
"""
    + _HEADER_DEPS
)

# A terrain classifier's output at one time (written by the runtime as /terrain/prediction).
TERRAIN_PREDICTION = (
    """\
std_msgs/Header header
string terrain
int32 class_index
float32 confidence
string[] class_names
float32[] probabilities
"""
    + _HEADER_DEPS
)

# Joint states (ROS 2 Humble sensor_msgs/msg/JointState): written by importers for wheel
# velocities (velocity, rad/s or m/s as the dataset gives them) and motor currents (effort).
JOINT_STATE = (
    """\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
"""
    + _HEADER_DEPS
)

# vision_msgs (ROS 2 Humble and later; not in rosbags' type store: written from the upstream
# interfaces). The runtime's classification: one ObjectHypothesis per class, class_id = str(index).
OBJECT_HYPOTHESIS = """\
string class_id
float64 score
"""

CLASSIFICATION = (
    """\
std_msgs/Header header
vision_msgs/ObjectHypothesis[] results
"""
    + _HEADER_DEPS
    + """\
================================================================================
MSG: vision_msgs/ObjectHypothesis
string class_id
float64 score
"""
)

VISION_CLASS = """\
uint16 class_id
string class_name
"""

# the class names of the Classification's class ids; published latched (transient local)
LABEL_INFO = (
    """\
std_msgs/Header header
vision_msgs/VisionClass[] class_map
float32 threshold
"""
    + _HEADER_DEPS
    + """\
================================================================================
MSG: vision_msgs/VisionClass
uint16 class_id
string class_name
"""
)

# diagnostic_msgs and lifecycle_msgs: rosbags' ROS 2 Humble definitions (its Header's ``time``
# spelled builtin_interfaces/Time, as in the types above; tests/test_msgs.py compares them)
_DIAGNOSTIC_STATUS = """\
byte OK=0
byte WARN=1
byte ERROR=2
byte STALE=3
byte level
string name
string message
string hardware_id
diagnostic_msgs/KeyValue[] values
"""

DIAGNOSTIC_ARRAY = (
    """\
std_msgs/Header header
diagnostic_msgs/DiagnosticStatus[] status
"""
    + _HEADER_DEPS
    + """\
================================================================================
MSG: diagnostic_msgs/DiagnosticStatus
"""
    + _DIAGNOSTIC_STATUS
    + """\
================================================================================
MSG: diagnostic_msgs/KeyValue
string key
string value
"""
)

_TRANSITION = """\
uint8 TRANSITION_CREATE=0
uint8 TRANSITION_CONFIGURE=1
uint8 TRANSITION_CLEANUP=2
uint8 TRANSITION_ACTIVATE=3
uint8 TRANSITION_DEACTIVATE=4
uint8 TRANSITION_UNCONFIGURED_SHUTDOWN=5
uint8 TRANSITION_INACTIVE_SHUTDOWN=6
uint8 TRANSITION_ACTIVE_SHUTDOWN=7
uint8 TRANSITION_DESTROY=8
uint8 TRANSITION_ON_CONFIGURE_SUCCESS=10
uint8 TRANSITION_ON_CONFIGURE_FAILURE=11
uint8 TRANSITION_ON_CONFIGURE_ERROR=12
uint8 TRANSITION_ON_CLEANUP_SUCCESS=20
uint8 TRANSITION_ON_CLEANUP_FAILURE=21
uint8 TRANSITION_ON_CLEANUP_ERROR=22
uint8 TRANSITION_ON_ACTIVATE_SUCCESS=30
uint8 TRANSITION_ON_ACTIVATE_FAILURE=31
uint8 TRANSITION_ON_ACTIVATE_ERROR=32
uint8 TRANSITION_ON_DEACTIVATE_SUCCESS=40
uint8 TRANSITION_ON_DEACTIVATE_FAILURE=41
uint8 TRANSITION_ON_DEACTIVATE_ERROR=42
uint8 TRANSITION_ON_SHUTDOWN_SUCCESS=50
uint8 TRANSITION_ON_SHUTDOWN_FAILURE=51
uint8 TRANSITION_ON_SHUTDOWN_ERROR=52
uint8 TRANSITION_ON_ERROR_SUCCESS=60
uint8 TRANSITION_ON_ERROR_FAILURE=61
uint8 TRANSITION_ON_ERROR_ERROR=62
uint8 TRANSITION_CALLBACK_SUCCESS=97
uint8 TRANSITION_CALLBACK_FAILURE=98
uint8 TRANSITION_CALLBACK_ERROR=99
uint8 id
string label
"""

_STATE = """\
uint8 PRIMARY_STATE_UNKNOWN=0
uint8 PRIMARY_STATE_UNCONFIGURED=1
uint8 PRIMARY_STATE_INACTIVE=2
uint8 PRIMARY_STATE_ACTIVE=3
uint8 PRIMARY_STATE_FINALIZED=4
uint8 TRANSITION_STATE_CONFIGURING=10
uint8 TRANSITION_STATE_CLEANINGUP=11
uint8 TRANSITION_STATE_SHUTTINGDOWN=12
uint8 TRANSITION_STATE_ACTIVATING=13
uint8 TRANSITION_STATE_DEACTIVATING=14
uint8 TRANSITION_STATE_ERRORPROCESSING=15
uint8 id
string label
"""

_SEP = "================================================================================\n"

TRANSITION_EVENT = (
    """\
uint64 timestamp
lifecycle_msgs/Transition transition
lifecycle_msgs/State start_state
lifecycle_msgs/State goal_state
"""
    + _SEP
    + "MSG: lifecycle_msgs/Transition\n"
    + _TRANSITION
    + _SEP
    + "MSG: lifecycle_msgs/State\n"
    + _STATE
)

MSGDEFS: dict[str, str] = {
    "sensor_msgs/msg/CompressedImage": COMPRESSED_IMAGE,
    "sensor_msgs/msg/Image": IMAGE,
    "sensor_msgs/msg/CameraInfo": CAMERA_INFO,
    "sensor_msgs/msg/Imu": IMU,
    "tf2_msgs/msg/TFMessage": TF_MESSAGE,
    "geometry_msgs/msg/Twist": TWIST,
    "nav_msgs/msg/Odometry": ODOMETRY,
    "nav_msgs/msg/Path": PATH,
    "std_msgs/msg/String": STRING,
    "sensor_msgs/msg/JointState": JOINT_STATE,
    "vinet_msgs/msg/TrackPwm": TRACK_PWM,
    "vinet_msgs/msg/TerrainPrediction": TERRAIN_PREDICTION,
    "vision_msgs/msg/Classification": CLASSIFICATION,
    "vision_msgs/msg/LabelInfo": LABEL_INFO,
    "diagnostic_msgs/msg/DiagnosticArray": DIAGNOSTIC_ARRAY,
    "lifecycle_msgs/msg/TransitionEvent": TRANSITION_EVENT,
}

#: ROS 2 services (``lifecycle_msgs``; rosbags has no services): ``pkg/srv/Name_Request`` and
#: ``_Response`` as rosidl splits a ``.srv``; an empty request has no fields here (rosidl's
#: ``structure_needs_at_least_one_member`` byte is not read). On DDS they carry rmw_cyclonedds'
#: request header first (``runtime/dds_types.py``).
SRVDEFS: dict[str, str] = {
    "lifecycle_msgs/srv/ChangeState_Request": "lifecycle_msgs/Transition transition\n"
    + _SEP
    + "MSG: lifecycle_msgs/Transition\n"
    + _TRANSITION,
    "lifecycle_msgs/srv/ChangeState_Response": "bool success\n",
    "lifecycle_msgs/srv/GetState_Request": "",
    "lifecycle_msgs/srv/GetState_Response": "lifecycle_msgs/State current_state\n"
    + _SEP
    + "MSG: lifecycle_msgs/State\n"
    + _STATE,
}


def ros_stamp(ns: int) -> dict:
    """A ``builtin_interfaces/Time`` (as a dict for the CDR writer) of nanoseconds since the epoch."""
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def ros_header(ns: int, frame_id: str) -> dict:
    """A ``std_msgs/Header`` (as a dict for the CDR writer): stamp ``ns``, frame ``frame_id``."""
    return {"stamp": ros_stamp(ns), "frame_id": frame_id}


def yaw_quaternion(yaw: float) -> dict:
    """A ``geometry_msgs/Quaternion`` (as a dict) of a rotation by ``yaw`` (rad) about z."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def odometry(
    ns: int,
    x: float,
    y: float,
    yaw: float,
    v: float,
    w: float,
    *,
    frame_id: str = "odom",
    child_frame_id: str = "base_link",
    pose_covariance: Sequence[float] | None = None,
    twist_covariance: Sequence[float] | None = None,
) -> dict:
    """A planar ``nav_msgs/Odometry`` (as a dict for the CDR writer): pose ``x, y`` (z = 0) and
    heading ``yaw`` in ``frame_id``, body twist ``v`` (linear.x) and ``w`` (angular.z) in
    ``child_frame_id``; covariances (36 values, row-major) default to zeros."""
    return {
        "header": ros_header(ns, frame_id),
        "child_frame_id": child_frame_id,
        "pose": {
            "pose": {
                "position": {"x": float(x), "y": float(y), "z": 0.0},
                "orientation": yaw_quaternion(float(yaw)),
            },
            "covariance": [0.0] * 36 if pose_covariance is None else list(pose_covariance),
        },
        "twist": {
            "twist": {
                "linear": {"x": float(v), "y": 0.0, "z": 0.0},
                "angular": {"x": 0.0, "y": 0.0, "z": float(w)},
            },
            "covariance": [0.0] * 36 if twist_covariance is None else list(twist_covariance),
        },
    }
