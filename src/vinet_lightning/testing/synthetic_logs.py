"""Write small synthetic ROS 2 logs (striped two-colour ground seen through a pinhole camera).

For tests and benchmarks that must not depend on the simulator: a unicycle drives over ground
stripes along x; camera frames are rendered by intersecting each pixel's ray with the ground, so
a patch warped back through the ground homography shows the stripe colours. Written either with
``mcap_ros2`` (this project's topic contract) or with ``rosbags`` (rosbag2, another naming).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from vinet_lightning.msgs import MSGDEFS, odometry, ros_header
from vinet_lightning.rotations import quat_from_matrix

__all__ = ["COLOURS", "SynthLog", "camera_pose", "render", "write_synthetic_log"]

# RGB colours of the synthetic terrains (distinct hues so a test can tell them apart).
COLOURS = {
    "concrete": (170, 170, 170),
    "grass": (40, 150, 40),
    "black_carpet": (25, 25, 25),
    "soil": (120, 80, 40),
    "mulch": (150, 60, 20),
    "green_carpet": (20, 110, 70),
    "asphalt": (70, 70, 80),
    "smooth_tiles": (220, 220, 200),
    "rocky_surface": (130, 120, 110),
    "wood_rocks": (160, 110, 70),
    "small_rocks": (110, 110, 100),
}
SKY = (150, 190, 230)


@dataclass
class SynthLog:
    """What to write. ``stripes``: (x_start, terrain) ascending; the robot starts at the origin."""

    duration_s: float = 10.0
    v: float = 0.4
    w: float = 0.0
    stripes: list[tuple[float, str]] = field(default_factory=lambda: [(-1e9, "concrete")])
    camera_hz: float = 10.0
    imu_hz: float = 200.0
    odom_hz: float = 50.0
    pwm_hz: float = 20.0
    width: int = 160
    height: int = 120
    fx: float = 110.0
    cam_xyz: tuple[float, float, float] = (0.15, 0.0, 0.45)
    cam_pitch_deg: float = 40.0
    start_ns: int = 1_000_000_000_000
    stop_after_s: float | None = None  # robot stands still from this time on
    camera: bool = True
    camera_info: bool = True
    tf_static: bool = True
    raw_image: str | None = None  # None: CompressedImage jpeg; "rgb8"/"bgr8"/"mono8": Image
    pwm_type: str = "vinet_msgs/msg/TrackPwm"  # or "std_msgs/msg/Float32MultiArray" (data[0:2])
    colours: dict[str, tuple[int, int, int]] = field(default_factory=dict)  # over COLOURS
    plan_offset_m: float | None = None  # write /plan: the driven path shifted sideways by this
    controller: str | None = None  # write /controller/active (std_msgs/String) with this name
    topics: dict[str, str] = field(default_factory=dict)  # stream -> topic overrides
    imu_nan_at_s: float | None = None  # one IMU message there gets imu_bad_value
    imu_bad_value: float = float("nan")
    imu_gap_s: tuple[float, float] | None = None
    imu_backwards_at_s: float | None = None
    seed: int = 0

    def terrain(self, x: np.ndarray) -> np.ndarray:
        """Index into ``stripes`` of the stripe that holds each x."""
        starts = np.array([s for s, _ in self.stripes])
        return np.clip(np.searchsorted(starts, x, side="right") - 1, 0, len(starts) - 1)


DEFAULT_TOPICS = {
    "image": "/camera/image/compressed",
    "camera_info": "/camera/camera_info",
    "tf_static": "/tf_static",
    "imu": "/imu/data",
    "pwm": "/cmd_pwm",
    "odom": "/odom",
    "terrain": "/terrain/ground_truth",
    "plan": "/plan",
    "active": "/controller/active",
}


def _pose(cfg: SynthLog, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Unicycle pose and speed at times t (s from start): x, y, yaw, v."""
    t_move = t if cfg.stop_after_s is None else np.minimum(t, cfg.stop_after_s)
    v = np.where(t < (cfg.stop_after_s if cfg.stop_after_s is not None else np.inf), cfg.v, 0.0)
    yaw = cfg.w * t_move
    if abs(cfg.w) < 1e-9:
        return cfg.v * t_move, np.zeros_like(t), yaw, v
    r = cfg.v / cfg.w
    return r * np.sin(yaw), r * (1 - np.cos(yaw)), yaw, v


def camera_pose(cfg: SynthLog) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (base <- optical) and translation of the camera in base_link."""
    p = math.radians(cfg.cam_pitch_deg)
    # optical axes in base: z forward-down, x right (-y base), y down-forward
    z = np.array([math.cos(p), 0.0, -math.sin(p)])
    x = np.array([0.0, -1.0, 0.0])
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1), np.array(cfg.cam_xyz)


def _k(cfg: SynthLog) -> np.ndarray:
    return np.array(
        [[cfg.fx, 0, (cfg.width - 1) / 2], [0, cfg.fx, (cfg.height - 1) / 2], [0, 0, 1.0]]
    )


def render(cfg: SynthLog, x: float, y: float, yaw: float, rng: np.random.Generator) -> np.ndarray:
    """RGB image (H, W, 3) of the striped ground seen from robot pose (x, y, yaw)."""
    r_bc, t_bc = camera_pose(cfg)
    c, s = math.cos(yaw), math.sin(yaw)
    r_wb = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    uu, vv = np.meshgrid(np.arange(cfg.width), np.arange(cfg.height))  # pixel centres (OpenCV)
    rays = np.linalg.inv(_k(cfg)) @ np.stack([uu.ravel(), vv.ravel(), np.ones(uu.size)])
    d = r_wb @ r_bc @ rays  # (3, N) in world
    cam = np.array([x, y, 0.0]) + r_wb @ t_bc
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = -cam[2] / d[2]
    ground = lam > 0
    gx = cam[0] + lam * d[0]
    gy = cam[1] + lam * d[1]
    pal = {**COLOURS, **cfg.colours}
    cols = np.array([pal.get(name, (200, 0, 200)) for _, name in cfg.stripes], dtype=np.float64)
    img = np.tile(np.array(SKY, dtype=np.float64), (uu.size, 1))
    idx = cfg.terrain(np.where(ground, gx, 0.0))
    # a fixed 5 cm checker texture, so patches are not flat colour
    tex = ((np.floor(gx / 0.05) + np.floor(gy / 0.05)) % 2) * 16 - 8
    img[ground] = cols[idx[ground]] + tex[ground, None]
    img += rng.normal(0, 3, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8).reshape(cfg.height, cfg.width, 3)


def _messages(cfg: SynthLog) -> list[tuple[int, str, str, dict]]:
    """All messages as (log_time_ns, stream, type, dict), time-sorted."""
    rng = np.random.default_rng(cfg.seed)
    out: list[tuple[int, str, str, dict]] = []
    order_key: dict[int, int] = {}  # message position -> the time it is written at
    ns = lambda t: cfg.start_ns + round(t * 1e9)  # noqa: E731
    hdr = lambda t, frame: ros_header(ns(t), frame)  # noqa: E731
    r_bc, t_bc = camera_pose(cfg)
    if cfg.tf_static:
        q = quat_from_matrix(r_bc)
        tfs = [
            {
                "header": hdr(0.0, "base_link"),
                "child_frame_id": "camera_optical_frame",
                "transform": {
                    "translation": dict(zip("xyz", map(float, t_bc))),
                    "rotation": dict(zip("xyzw", q)),
                },
            },
            {
                "header": hdr(0.0, "base_link"),
                "child_frame_id": "imu_link",
                "transform": {
                    "translation": {"x": 0.0, "y": 0.0, "z": 0.1},
                    "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                },
            },
        ]
        out.append((ns(0.0), "tf_static", "tf2_msgs/msg/TFMessage", {"transforms": tfs}))
    t_odom = np.arange(0, cfg.duration_s, 1 / cfg.odom_hz)
    x, y, yaw, v = _pose(cfg, t_odom)
    for i, t in enumerate(t_odom):
        w = cfg.w if v[i] > 0 else 0.0
        msg = odometry(ns(t), x[i], y[i], yaw[i], v[i], w)
        out.append((ns(t), "odom", "nav_msgs/msg/Odometry", msg))
    if cfg.plan_offset_m is not None:  # a tracking log: the reference the robot followed
        t_plan = np.arange(0, cfg.duration_s, 0.1)
        xp, yp, yawp, _ = _pose(cfg, t_plan)
        dx, dy = -np.sin(yawp) * cfg.plan_offset_m, np.cos(yawp) * cfg.plan_offset_m
        poses = [
            {
                "header": hdr(t, "odom"),
                "pose": {
                    "position": {"x": float(xp[i] + dx[i]), "y": float(yp[i] + dy[i]), "z": 0.0},
                    "orientation": {"z": math.sin(yawp[i] / 2), "w": math.cos(yawp[i] / 2)},
                },
            }
            for i, t in enumerate(t_plan)
        ]
        out.append(
            (ns(0.0), "plan", "nav_msgs/msg/Path", {"header": hdr(0.0, "odom"), "poses": poses})
        )
    if cfg.controller:
        for t in np.arange(0, cfg.duration_s, 0.5):
            out.append((ns(t), "active", "std_msgs/msg/String", {"data": cfg.controller}))
    t_imu = np.arange(0, cfg.duration_s, 1 / cfg.imu_hz)
    xi, _, _, vi = _pose(cfg, t_imu)
    ter = cfg.terrain(xi)
    for i, t in enumerate(t_imu):
        if cfg.imu_gap_s and cfg.imu_gap_s[0] <= t < cfg.imu_gap_s[1]:
            continue
        # terrain-dependent vibration: stripe k shakes at (4 + 6k) Hz, amplitude ~ speed
        f = 4.0 + 6.0 * ter[i]
        az = 9.81 + vi[i] * (1 + ter[i]) * math.sin(2 * math.pi * f * t) + rng.normal(0, 0.05)
        vals = [rng.normal(0, 0.05), vi[i] * cfg.w + rng.normal(0, 0.05), az]
        gyro = [rng.normal(0, 0.01), rng.normal(0, 0.01), (cfg.w if vi[i] > 0 else 0.0)]
        if cfg.imu_nan_at_s is not None and abs(t - cfg.imu_nan_at_s) < 0.5 / cfg.imu_hz:
            vals[0] = cfg.imu_bad_value
        t_stamp = t
        if (
            cfg.imu_backwards_at_s is not None
            and abs(t - cfg.imu_backwards_at_s) < 0.5 / cfg.imu_hz
        ):
            t_stamp = t - 0.5
        order_key[len(out)] = ns(t)  # written when recorded, stamped earlier: time goes backwards
        out.append(
            (
                ns(t_stamp),
                "imu",
                "sensor_msgs/msg/Imu",
                {
                    "header": hdr(t_stamp, "imu_link"),
                    "orientation": {"w": 1.0},
                    "angular_velocity": dict(zip("xyz", map(float, gyro))),
                    "linear_acceleration": dict(zip("xyz", map(float, vals))),
                },
            )
        )
    t_pwm = np.arange(0, cfg.duration_s, 1 / cfg.pwm_hz)
    _, _, _, vp = _pose(cfg, t_pwm)
    for i, t in enumerate(t_pwm):
        wl = cfg.w if vp[i] > 0 else 0.0
        left, right = float(vp[i] - 0.2 * wl), float(vp[i] + 0.2 * wl)
        if cfg.pwm_type == "std_msgs/msg/Float32MultiArray":
            msg = {"layout": {"dim": [], "data_offset": 0}, "data": [left, right]}
        else:
            msg = {"header": hdr(t, "base_link"), "left": left, "right": right}
        out.append((ns(t), "pwm", cfg.pwm_type, msg))
    if cfg.camera:
        t_cam = np.arange(0, cfg.duration_s, 1 / cfg.camera_hz)
        xc, yc, yawc, _ = _pose(cfg, t_cam)
        terc = cfg.terrain(xc)
        k = _k(cfg)
        for i, t in enumerate(t_cam):
            img = render(cfg, xc[i], yc[i], yawc[i], rng)
            h = hdr(t, "camera_optical_frame")
            if cfg.raw_image is None:
                _, buf = cv2.imencode(".jpg", img[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 90])
                msg = {"header": h, "format": "jpeg", "data": buf.tobytes()}
                out.append((ns(t), "image", "sensor_msgs/msg/CompressedImage", msg))
            else:
                arr = {
                    "rgb8": img,
                    "bgr8": img[:, :, ::-1],
                    "mono8": cv2.cvtColor(img, cv2.COLOR_RGB2GRAY),
                }[cfg.raw_image]
                ch = 1 if arr.ndim == 2 else 3
                out.append(
                    (
                        ns(t),
                        "image",
                        "sensor_msgs/msg/Image",
                        {
                            "header": h,
                            "height": cfg.height,
                            "width": cfg.width,
                            "encoding": cfg.raw_image,
                            "is_bigendian": 0,
                            "step": cfg.width * ch,
                            "data": np.ascontiguousarray(arr).tobytes(),
                        },
                    )
                )
            if cfg.camera_info:
                out.append(
                    (
                        ns(t),
                        "camera_info",
                        "sensor_msgs/msg/CameraInfo",
                        {
                            "header": h,
                            "height": cfg.height,
                            "width": cfg.width,
                            "distortion_model": "plumb_bob",
                            "d": [0.0] * 5,
                            "k": k.ravel().tolist(),
                            "r": np.eye(3).ravel().tolist(),
                            "p": np.hstack([k, np.zeros((3, 1))]).ravel().tolist(),
                        },
                    )
                )
            name = cfg.stripes[terc[i]][1]
            out.append((ns(t), "terrain", "std_msgs/msg/String", {"data": name}))
    keys = [order_key.get(i, m[0]) for i, m in enumerate(out)]
    return [out[i] for i in sorted(range(len(out)), key=lambda i: keys[i])]


def write_synthetic_log(
    path: str | Path,
    cfg: SynthLog | None = None,
    *,
    writer: str = "mcap_ros2",
    storage: str = "mcap",
    metadata: dict[str, dict[str, str]] | None = None,
    chunk_size: int = 256 * 1024,
) -> Path:
    """Write a log: ``writer="mcap_ros2"`` (a bare .mcap) or ``"rosbags"`` (a rosbag2 directory
    with ``storage`` "mcap" or "sqlite3"). Topic names: ``cfg.topics`` over the defaults."""
    cfg = cfg or SynthLog()
    path = Path(path)
    topics = {**DEFAULT_TOPICS, **cfg.topics}
    msgs = _messages(cfg)
    if writer == "mcap_ros2":
        _write_mcap(path, msgs, topics, metadata or {}, chunk_size)
    elif writer == "rosbags":
        _write_rosbags(path, msgs, topics, storage)
    else:
        raise ValueError(f"writer {writer!r}")
    return path


def _write_mcap(path: Path, msgs: list, topics: dict, metadata: dict, chunk_size: int) -> None:
    from mcap_ros2.writer import Writer

    with path.open("wb") as fh:
        w = Writer(fh, chunk_size=chunk_size)
        schemas: dict[str, Any] = {}
        for t, stream, typ, msg in msgs:
            if typ not in schemas:
                schemas[typ] = w.register_msgdef(typ, MSGDEFS[typ])
            w.write_message(topics[stream], schemas[typ], msg, log_time=t, publish_time=t)
        for name, data in metadata.items():
            w._writer.add_metadata(name, data)
        w.finish()


def _write_rosbags(path: Path, msgs: list, topics: dict, storage: str) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    from vinet_lightning.logs.reader import typestore

    store = typestore()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns: dict[str, Any] = {}
        for t, stream, typ, msg in msgs:
            if stream not in conns:
                conns[stream] = w.add_connection(topics[stream], typ, typestore=store)
            obj = _build(store, typ, msg)
            w.write(conns[stream], t, store.serialize_cdr(obj, typ))


def _build(store: Any, typ: str, value: dict) -> Any:
    """A rosbags message object from a (partial) dict, defaults for missing fields."""
    _, fields = store.fielddefs[typ]
    kwargs = {}
    for name, (node, spec) in fields:
        v = value.get(name)
        kwargs[name] = _field(store, node, spec, v)
    return store.types[typ](**kwargs)


_NP = {
    "float64": np.float64,
    "float32": np.float32,
    "uint8": np.uint8,
    "int32": np.int32,
    "uint32": np.uint32,
    "int8": np.int8,
    "uint16": np.uint16,
    "int16": np.int16,
    "int64": np.int64,
    "uint64": np.uint64,
    "bool": np.bool_,
}


def _field(store: Any, node: int, spec: Any, v: Any) -> Any:
    if node == 1:  # base
        kind = spec[0]
        if kind == "string":
            return "" if v is None else str(v)
        if kind == "bool":
            return bool(v)
        conv: Callable = float if kind.startswith("float") else int
        return conv(0 if v is None else v)
    if node == 2:  # nested
        return _build(store, spec, v or {})
    (sub_node, sub_spec), n = spec
    if sub_node == 1 and sub_spec[0] != "string":
        dt = _NP[sub_spec[0]]
        if v is None:
            return np.zeros(n, dtype=dt)
        if isinstance(v, (bytes, bytearray)):
            return np.frombuffer(v, dtype=dt).copy()
        return np.asarray(v, dtype=dt)
    return [_field(store, sub_node, sub_spec, x) for x in (v or [])]
