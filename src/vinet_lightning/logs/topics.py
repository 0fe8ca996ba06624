"""Which topic carries which stream in a log (a robot's naming), loaded from conf/data/topics/."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError

__all__ = ["STREAM_TYPES", "Extrinsics", "Intrinsics", "TopicMap", "load_topic_map"]

# Accepted ROS 2 types per stream; a mapped topic of another type is an "unknown message type".
STREAM_TYPES: dict[str, tuple[str, ...]] = {
    "image": ("sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image"),
    "camera_info": ("sensor_msgs/msg/CameraInfo",),
    "tf_static": ("tf2_msgs/msg/TFMessage",),
    "imu": ("sensor_msgs/msg/Imu",),
    "pwm": (),  # any type: fields are read through `pwm_fields`
    "cmd_vel": ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"),
    "odom": ("nav_msgs/msg/Odometry",),
    "plan": ("nav_msgs/msg/Path",),
    "terrain": ("std_msgs/msg/String",),
}


@dataclass(frozen=True)
class Extrinsics:
    """A sensor's pose in the base frame: translation (m) and rotation quaternion (x, y, z, w)."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera for logs without CameraInfo: image size, K row-major, distortion d."""

    width: int
    height: int
    k: tuple[float, ...]
    d: tuple[float, ...] = ()


@dataclass(frozen=True)
class TopicMap:
    """Topic names per stream plus the few robot facts a log may lack (see default.yaml)."""

    name: str = "default"
    time_base: str = "log"
    image: str | None = "/camera/image/compressed"
    camera_info: str | None = "/camera/camera_info"
    tf_static: str | None = "/tf_static"
    imu: str = "/imu/data"
    pwm: str | None = "/cmd_pwm"
    pwm_fields: tuple[str, ...] = ("left", "right")  # actuation channels (2 PWM; any number)
    cmd_vel: str | None = "/cmd_vel"
    odom: str = "/odom"
    plan: str | None = "/plan"
    terrain: str | None = "/terrain/ground_truth"
    base_frame: str = "base_link"
    camera_extrinsics: Extrinsics | None = None
    imu_extrinsics: Extrinsics | None = None
    camera_intrinsics: Intrinsics | None = None

    def __post_init__(self) -> None:
        if self.time_base not in ("log", "header"):
            raise ConfigError(f"time_base: {self.time_base!r} is not one of 'log', 'header'")
        if not self.pwm_fields:
            raise ConfigError("pwm_fields: name at least one field of the pwm topic's messages")

    def streams(self) -> dict[str, str]:
        """Stream name -> topic, for the streams this map names."""
        out = {}
        for stream in STREAM_TYPES:
            topic = getattr(self, stream)
            if topic:
                out[stream] = topic
        return out

    def to_dict(self) -> dict:
        """Plain-data form (for hashing into the preprocessing fingerprint)."""
        return dataclasses.asdict(self)


def load_topic_map(name_or_path: str | Path | TopicMap | None = None) -> TopicMap:
    """A TopicMap from ``conf/data/topics/<name>.yaml`` or a YAML path (None: ``default``)."""
    if isinstance(name_or_path, TopicMap):
        return name_or_path
    name_or_path = name_or_path or "default"
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = conf_path("data", "topics", f"{name_or_path}.yaml")
        if not path.is_file():
            have = sorted(p.stem for p in path.parent.glob("*.yaml"))
            raise ConfigError(
                f"topic map {name_or_path!r}: no {path}; available: {', '.join(have) or 'none'}"
            )
    if not path.is_file():
        raise ConfigError(f"topic map {path}: no such file")
    st = path.stat()
    return _load_cached(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=32)
def _load_cached(path: str, mtime_ns: int, size: int) -> TopicMap:
    # keyed by mtime and size, so an edited topic map is read again
    return from_dict(TopicMap, load_yaml(path) or {}, path)
