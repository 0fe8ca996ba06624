"""ROS 2 messages ↔ the loop's numbers, for any message object with the standard field names
(rclpy's on the robot, rosbags' or mcap_ros2's in tests and replay).

Inputs read the same fields as the training pipeline (``logs/streams.py``): IMU accel and gyro,
odometry pose (yaw from the quaternion) and twist, the PWM fields of the topic map, camera
models from CameraInfo and /tf_static. Outputs are plain dicts (the CDR writer's form), which
:func:`fill` copies into a ROS message object.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from vinet_lightning.logs.streams import yaw_of
from vinet_lightning.msgs import ros_header
from vinet_lightning.preprocess.geometry import Camera, StaticTf

__all__ = [
    "camera_model",
    "classification_message",
    "event_message",
    "fill",
    "imu_rotation",
    "imu_sample",
    "label_info_message",
    "odom_sample",
    "path_message",
    "path_reference_rows",
    "prediction_message",
    "stamp_s",
    "track_pwm_message",
    "twist_message",
]


def stamp_s(msg: Any) -> float:
    """A message's header stamp in seconds."""
    st = msg.header.stamp
    return int(st.sec) + int(st.nanosec) * 1e-9


def _ns(t: float) -> int:
    return round(t * 1e9)


def imu_sample(msg: Any) -> np.ndarray:
    """sensor_msgs/Imu → (6,) ax ay az wx wy wz in the IMU's frame."""
    a, w = msg.linear_acceleration, msg.angular_velocity
    return np.array([a.x, a.y, a.z, w.x, w.y, w.z], dtype=np.float64)


def odom_sample(msg: Any) -> tuple[float, float, float, float, float]:
    """nav_msgs/Odometry → x, y, yaw, v (linear.x), ω (angular.z)."""
    p, tw = msg.pose.pose, msg.twist.twist
    return (
        float(p.position.x),
        float(p.position.y),
        float(yaw_of(p.orientation)),
        float(tw.linear.x),
        float(tw.angular.z),
    )


def camera_model(info: Any, tf: StaticTf, base_frame: str = "base_link") -> Camera:
    """sensor_msgs/CameraInfo and the static transforms → the pipeline's Camera model."""
    m = tf.lookup(str(info.header.frame_id), base_frame)
    if m is None:
        raise ValueError(f"no transform {base_frame} -> {info.header.frame_id} in /tf_static")
    return Camera(
        int(info.width),
        int(info.height),
        np.asarray(info.k, float).reshape(3, 3),
        np.asarray(info.d, float),
        m[:3, :3],
        m[:3, 3],
    )


def imu_rotation(frame_id: str, tf: StaticTf, base_frame: str = "base_link") -> np.ndarray | None:
    """Rotation base <- IMU frame from the static transforms (None when unknown)."""
    m = tf.lookup(base_frame, frame_id)
    return None if m is None else m[:3, :3]


def path_reference_rows(msg: Any) -> np.ndarray:
    """nav_msgs/Path with stamped poses → reference rows (M, 6) t, x, y, yaw, v, ω (v and ω by
    finite differences; the reference the NMPC tracks, ``replay.PathReference``'s input)."""
    rows = []
    for ps in msg.poses:
        p = ps.pose
        rows.append((stamp_s(ps), p.position.x, p.position.y, yaw_of(p.orientation)))
    a = np.array(rows, dtype=np.float64).reshape(-1, 4)
    if len(a) < 2 or not np.all(np.diff(a[:, 0]) > 0):
        raise ValueError("a reference Path needs >= 2 poses with increasing header stamps")
    dt = np.diff(a[:, 0])
    v = np.hypot(np.diff(a[:, 1]), np.diff(a[:, 2])) / dt
    w = np.diff(np.unwrap(a[:, 3])) / dt
    v, w = np.append(v, v[-1]), np.append(w, w[-1])
    return np.column_stack([a, v, w])


def prediction_message(pred: Any, class_names: list[str], frame_id: str = "base_link") -> dict:
    """vinet_msgs/TerrainPrediction of a ``runtime.perception.Prediction``."""
    k = class_names.index(pred.terrain) if pred.terrain else -1
    return {
        "header": ros_header(_ns(pred.t), frame_id),
        "terrain": pred.terrain or "",
        "class_index": k,
        "confidence": float(pred.confidence),
        "class_names": list(class_names),
        "probabilities": [float(p) for p in pred.probabilities],
    }


def classification_message(pred: Any, frame_id: str = "base_link") -> dict:
    """vision_msgs/Classification of a ``runtime.perception.Prediction``: one ObjectHypothesis
    per class, ``class_id`` = str(index) (the class names: :func:`label_info_message`), score =
    the model's probability; a non-finite prediction has no hypotheses."""
    probs = [float(p) for p in pred.probabilities]
    ok = pred.terrain is not None and all(math.isfinite(p) for p in probs)
    return {
        "header": ros_header(_ns(pred.t), frame_id),
        "results": [{"class_id": str(k), "score": p} for k, p in enumerate(probs)] if ok else [],
    }


def label_info_message(t: float, class_names: list[str], frame_id: str = "base_link") -> dict:
    """vision_msgs/LabelInfo: class index → name (threshold 0: every hypothesis is reported)."""
    return {
        "header": ros_header(_ns(t), frame_id),
        "class_map": [{"class_id": k, "class_name": n} for k, n in enumerate(class_names)],
        "threshold": 0.0,
    }


def event_message(t: float, kind: str, detail: str = "") -> dict:
    """std_msgs/String of a runtime event (/runtime/events): JSON t, kind, detail."""
    return {"data": json.dumps({"t": t, "kind": kind, "detail": detail})}


def twist_message(u: Any) -> dict:
    """geometry_msgs/Twist of u = [v, ω]."""
    return {
        "linear": {"x": float(u[0]), "y": 0.0, "z": 0.0},
        "angular": {"x": 0.0, "y": 0.0, "z": float(u[1])},
    }


def track_pwm_message(t: float, pwm: tuple[float, float], frame_id: str = "base_link") -> dict:
    """vinet_msgs/TrackPwm (signed duty per track)."""
    return {"header": ros_header(_ns(t), frame_id), "left": float(pwm[0]), "right": float(pwm[1])}


def path_message(t: float, states: Any, frame_id: str) -> dict:
    """nav_msgs/Path of planned states (N, 3) x, y, θ (stamped ``t``)."""
    hdr = ros_header(_ns(t), frame_id)
    poses = []
    for x, y, th in states:
        poses.append(
            {
                "header": hdr,
                "pose": {
                    "position": {"x": float(x), "y": float(y), "z": 0.0},
                    "orientation": {
                        "x": 0.0,
                        "y": 0.0,
                        "z": math.sin(th / 2),
                        "w": math.cos(th / 2),
                    },
                },
            }
        )
    return {"header": hdr, "poses": poses}


def fill(msg: Any, fields: dict, factory: Any = None) -> Any:
    """Copy a message dict into a ROS message object (rclpy's), recursing into sub-messages;
    ``factory(parent, name)`` makes the element message of a list field (e.g. PoseStamped)."""
    for name, value in fields.items():
        if isinstance(value, dict):
            fill(getattr(msg, name), value, factory)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            items = []
            for v in value:
                items.append(fill(factory(msg, name), v, factory))
            setattr(msg, name, items)
        else:
            setattr(msg, name, value)
    return msg
