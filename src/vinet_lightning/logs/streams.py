"""A log's time series as numpy arrays (odometry, PWM, IMU, cmd_vel, plan, terrain)."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.errors import LogError
from vinet_lightning.logs.fastcdr import table
from vinet_lightning.logs.reader import LogData, read_log
from vinet_lightning.logs.semantic import semantic_labels
from vinet_lightning.logs.topics import STREAM_TYPES, TopicMap, load_topic_map

__all__ = [
    "CMD_VEL_COLUMNS",
    "IMU_COLUMNS",
    "ODOM_COLUMNS",
    "PLAN_COLUMNS",
    "PWM_COLUMNS",
    "Streams",
    "extract_streams",
    "field_getter",
    "load_streams",
    "msg_time_ns",
    "yaw_from_quaternions",
    "yaw_of",
]

ODOM_COLUMNS = ("t", "x", "y", "yaw", "v", "w")
PWM_COLUMNS = ("t", "left", "right")
IMU_COLUMNS = ("t", "ax", "ay", "az", "wx", "wy", "wz")
CMD_VEL_COLUMNS = ("t", "v", "w")
PLAN_COLUMNS = ("t", "x", "y")
TERRAIN_DTYPE = np.dtype([("t", "f8"), ("name", "U64")])


@dataclass
class Streams:
    """Time series of one log; times in seconds (float64, the map's time base).

    ``odom`` (N,6) t,x,y,yaw,v,w (twist in base_link: v = linear.x, w = angular.z);
    ``pwm`` (N,1+k) t and the topic map's k ``pwm_fields`` (default left, right); ``imu`` (N,7) t,ax,ay,az,wx,wy,wz (sensor frame, as logged);
    ``cmd_vel`` (N,3) t,v,w or None; ``plan`` (N,3) t,x,y or None (poses of all Path messages,
    latest message wins per pose time); ``terrain`` structured (t, name) or None.
    Missing streams are empty (0, k) arrays (odom, pwm, imu) or None (the others).
    """

    path: Path
    odom: np.ndarray
    pwm: np.ndarray
    imu: np.ndarray
    cmd_vel: np.ndarray | None = None
    plan: np.ndarray | None = None
    terrain: np.ndarray | None = None
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def t0(self) -> float:
        """The log's first odometry/IMU time: the origin of a sidecar's time ranges."""
        firsts = [float(v[0, 0]) for v in (self.odom, self.imu) if len(v)]
        return min(firsts) if firsts else 0.0

    def semantic(self, sidecar=None):
        """The log's semantic labels (``labels.semantic_labels``: sidecar, topic, metadata)."""

        return semantic_labels(self.path, self.t0, self.terrain, self.metadata, sidecar)

    def terrain_at(self, t: np.ndarray) -> np.ndarray:
        """Terrain name in force at times ``t`` (latest message at or before; '' before any)."""
        t = np.asarray(t, dtype=np.float64)
        if self.terrain is None or len(self.terrain) == 0:
            return np.full(t.shape, "", dtype="U64")
        i = np.searchsorted(self.terrain["t"], t, side="right") - 1
        out = self.terrain["name"][np.clip(i, 0, None)].copy()
        out[i < 0] = ""
        return out


def load_streams(
    path_or_dir: str | Path,
    topics: TopicMap | str | dict[str, str] | None = None,
    *,
    require: Sequence[str] = (),
) -> Streams:
    """Read one log (.mcap file or rosbag2 directory) into :class:`Streams`.

    ``topics``: a TopicMap, the name of a map in conf/data/topics/ (default ``default``), or a
    dict of stream -> topic overriding the default map (e.g. ``{"odom": "/robot/odom"}``).
    ``require`` names streams that must be present (LogError naming file and topic otherwise).
    """
    tmap = _resolve(topics)
    log = read_log(path_or_dir, set(tmap.streams().values()))
    return extract_streams(log, tmap, require=require)


def _resolve(topics: TopicMap | str | dict[str, str] | None) -> TopicMap:
    if isinstance(topics, dict):
        return dataclasses.replace(load_topic_map("default"), **topics)
    return load_topic_map(topics)


def extract_streams(log: LogData, tmap: TopicMap, *, require: Sequence[str] = ()) -> Streams:
    """Turn a read log's messages into Streams (checks types, order and finiteness)."""
    check_types(log, tmap)
    for stream in require:
        topic = getattr(tmap, stream)
        if not topic or not log.messages.get(topic):
            raise LogError(
                f"{log.path}: required topic {topic!r} ({stream}) has no messages; topics in "
                f"the log: {', '.join(sorted(log.types)) or 'none'}. Map it in "
                "conf/data/topics/<robot>.yaml"
            )
    header = tmap.time_base == "header"

    def rows(stream: str, fn: Any, width: int) -> np.ndarray:
        topic = getattr(tmap, stream)
        fast = _bulk(log, topic, stream, tmap, header) if topic else None
        if fast is not None:
            return clean_series(fast, log, topic)
        msgs = log.messages.get(topic, []) if topic else []
        out = np.empty((len(msgs), width), dtype=np.float64)
        for i, (t_log, msg) in enumerate(msgs):
            out[i, 0] = msg_time_ns(msg, t_log, header) * 1e-9
            out[i, 1:] = fn(msg)
        return clean_series(out, log, topic or stream)

    odom = rows("odom", _odom_row, 6)
    imu = rows("imu", _imu_row, 7)
    pwm_get = [field_getter(f) for f in tmap.pwm_fields]

    def pwm_row(m: Any) -> list[float]:
        try:
            return [float(g(m)) for g in pwm_get]
        except (AttributeError, IndexError, KeyError, TypeError, ValueError):
            fields = [f for f in dir(m) if not f.startswith("_")]
            raise LogError(
                f"{log.path}: topic {tmap.pwm} ({type(m).__name__}): the topic map's pwm_fields "
                f"{list(tmap.pwm_fields)} do not name {len(pwm_get)} numbers of its messages (fields: "
                f"{', '.join(fields)}); set pwm_fields in the topic map, e.g. [left, right] or "
                '["data[0]", "data[1]"]'
            ) from None

    pwm = rows("pwm", pwm_row, 1 + len(pwm_get))
    streams = Streams(path=log.path, odom=odom, pwm=pwm, imu=imu, metadata=log.metadata)
    if tmap.cmd_vel and log.messages.get(tmap.cmd_vel):
        streams.cmd_vel = rows("cmd_vel", _twist_row, 3)
    if tmap.plan and log.messages.get(tmap.plan):
        streams.plan = _plan(log.messages[tmap.plan], header)
    if tmap.terrain and log.messages.get(tmap.terrain):
        msgs = log.messages[tmap.terrain]
        ter = np.array(
            [(msg_time_ns(m, t, header) * 1e-9, str(m.data)) for t, m in msgs], dtype=TERRAIN_DTYPE
        )
        keep = _increasing(ter["t"], log, tmap.terrain)
        streams.terrain = ter[keep]
    streams.warnings = list(log.warnings)
    return streams


def _bulk(log: LogData, topic: str, stream: str, tmap: TopicMap, header: bool) -> np.ndarray | None:
    """The rows of a stream decoded in one numpy pass (fixed-layout types), else None."""

    raw = log.raw.get(topic)
    if not raw or stream not in ("odom", "imu", "pwm", "cmd_vel"):
        return None
    typ = log.types.get(topic, "")
    if stream == "pwm" and (
        typ != "vinet_msgs/msg/TrackPwm" or tuple(tmap.pwm_fields) != ("left", "right")
    ):
        return None
    tab = table(typ, [d for _, d in raw])
    if tab is None:
        return None
    stamps, d = tab
    t_log = np.fromiter((t for t, _ in raw), dtype=np.int64, count=len(raw))
    t = np.where(stamps > 0, stamps, t_log) if header else t_log
    if stream == "imu":  # linear_acceleration at 25, angular_velocity at 13
        cols = [d[:, 25], d[:, 26], d[:, 27], d[:, 13], d[:, 14], d[:, 15]]
    elif stream == "odom":  # position 0..2, orientation 3..6, twist linear 43.., angular 46..
        qx, qy, qz, qw = d[:, 3], d[:, 4], d[:, 5], d[:, 6]
        yaw = yaw_from_quaternions(qx, qy, qz, qw)
        cols = [d[:, 0], d[:, 1], yaw, d[:, 43], d[:, 48]]
    elif stream == "pwm":
        cols = [d[:, 0], d[:, 1]]
    else:  # Twist: linear.x, angular.z
        cols = [d[:, 0], d[:, 5]]
    return np.column_stack([t * 1e-9, *cols])


def check_types(log: LogData, tmap: TopicMap) -> None:
    """A mapped topic whose type is not one that stream accepts raises LogError."""
    for stream, topic in tmap.streams().items():
        have = log.types.get(topic)
        allowed = STREAM_TYPES[stream]
        if have is not None and allowed and have not in allowed:
            raise LogError(
                f"{log.path}: topic {topic} ({stream}) has message type {have!r}; expected "
                f"{' or '.join(allowed)}. Remap the topic in conf/data/topics/<robot>.yaml"
            )


def msg_time_ns(msg: Any, t_log: int, header: bool) -> int:
    """The message's time in ns: its header stamp when ``header`` and it has one, else log time."""
    if header:
        h = getattr(msg, "header", None)
        if h is not None:
            ns = int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)
            if ns > 0:
                return ns
    return int(t_log)


def clean_series(arr: np.ndarray, log: LogData, topic: str) -> np.ndarray:
    """Drop rows with NaN/inf and rows whose time does not increase; warn naming topic and time."""
    if len(arr) == 0:
        return arr
    finite = np.isfinite(arr).all(axis=1)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        log.warn(
            f"topic {topic}: {len(bad)} message(s) with NaN/inf dropped (first at "
            f"t={arr[bad[0], 0]:.3f} s)"
        )
        arr = arr[finite]
    return arr[_increasing(arr[:, 0], log, topic)]


def _increasing(t: np.ndarray, log: LogData, topic: str) -> np.ndarray:
    """Mask keeping messages whose time exceeds every earlier one (time going backwards)."""
    if len(t) == 0:
        return np.ones(0, dtype=bool)
    prev_max = np.maximum.accumulate(np.concatenate([[-np.inf], t[:-1]]))
    keep = t > prev_max
    if not keep.all():
        bad = np.flatnonzero(~keep)
        log.warn(
            f"topic {topic}: time goes backwards or repeats at t={t[bad[0]]:.6f} s "
            f"(after {prev_max[bad[0]]:.6f} s); {len(bad)} message(s) dropped"
        )
    return keep


def yaw_from_quaternions(qx: Any, qy: Any, qz: Any, qw: Any) -> np.ndarray:
    """Headings (rad) of arrays of quaternion components (how /odom rows get their yaw)."""
    return np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def yaw_of(q: Any) -> float:
    """Heading (rad) of a quaternion message (x, y, z, w)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _odom_row(m: Any) -> list[float]:
    p = m.pose.pose
    tw = m.twist.twist
    return [p.position.x, p.position.y, yaw_of(p.orientation), tw.linear.x, tw.angular.z]


def _imu_row(m: Any) -> list[float]:
    a, w = m.linear_acceleration, m.angular_velocity
    return [a.x, a.y, a.z, w.x, w.y, w.z]


def _twist_row(m: Any) -> list[float]:
    tw = getattr(m, "twist", m)  # TwistStamped or Twist
    return [tw.linear.x, tw.angular.z]


def _plan(msgs: list[tuple[int, Any]], header: bool) -> np.ndarray:
    by_t: dict[float, tuple[float, float]] = {}
    for t_log, m in msgs:
        t_msg = msg_time_ns(m, t_log, True) * 1e-9
        for k, ps in enumerate(m.poses):
            ns = int(ps.header.stamp.sec) * 1_000_000_000 + int(ps.header.stamp.nanosec)
            # poses without stamps: order within the message, from the message's time
            t = ns * 1e-9 if ns > 0 else t_msg + 1e-6 * k
            by_t[t] = (ps.pose.position.x, ps.pose.position.y)
    ts = sorted(by_t)
    return np.array([(t, *by_t[t]) for t in ts], dtype=np.float64).reshape(-1, 3)


_PART = re.compile(r"^([A-Za-z_]\w*)(?:\[(\d+)\])?$")


def field_getter(spec: str) -> Any:
    """An accessor for an attribute path like ``left`` or ``data[1]`` or ``cmd.left``."""
    parts = []
    for part in spec.split("."):
        m = _PART.match(part)
        if not m:
            raise LogError(
                f"pwm_fields: {spec!r} is not an attribute path like 'left' or 'data[0]'"
            )
        parts.append((m.group(1), None if m.group(2) is None else int(m.group(2))))

    def get(msg: Any) -> Any:
        for name, idx in parts:
            msg = getattr(msg, name)
            if idx is not None:
                msg = msg[idx]
        return msg

    return get
