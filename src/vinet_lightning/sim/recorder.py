"""Recording: run a driver in a world and write a ROS 2 MCAP log (topics: :data:`TOPICS`).

The messages are built by :mod:`vinet_lightning.sim.sensors` (shared with the live sensors).
"""

from __future__ import annotations

import inspect
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vinet_lightning import __version__
from vinet_lightning.atomic import atomic_path, check_overwrite
from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.msgs import MSGDEFS, ros_header
from vinet_lightning.sim.drivers import (
    Driver,
    ExcitationDriver,
    PurePursuitDriver,
    WanderDriver,
    ZeroDriver,
    reference_path,
)
from vinet_lightning.sim.imu import make_profiles, simulate_imu
from vinet_lightning.sim.robot import Robot
from vinet_lightning.sim.sensors import (
    HISTORY_FIELDS,
    START_NS,
    cmd_vel_message,
    encode_jpeg,
    frame_indices,
    imu_message,
    odom_message,
    odom_rng,
    path_message,
    pwm_message,
    seed_for,
    stamp_ns,
    static_transforms,
)
from vinet_lightning.sim.simulator import Rollout, Simulator
from vinet_lightning.sim.world import World

__all__ = [
    "TOPICS",
    "RecordResult",
    "RecorderSettings",
    "load_recorder_settings",
    "make_driver",
    "record",
]

SIM_VERSION = f"vinet_sim/{__version__}"
TOPICS = {
    "image": ("/camera/image/compressed", "sensor_msgs/msg/CompressedImage"),
    "camera_info": ("/camera/camera_info", "sensor_msgs/msg/CameraInfo"),
    "tf_static": ("/tf_static", "tf2_msgs/msg/TFMessage"),
    "imu": ("/imu/data", "sensor_msgs/msg/Imu"),
    "pwm": ("/cmd_pwm", "vinet_msgs/msg/TrackPwm"),
    "cmd_vel": ("/cmd_vel", "geometry_msgs/msg/Twist"),
    "odom": ("/odom", "nav_msgs/msg/Odometry"),
    "plan": ("/plan", "nav_msgs/msg/Path"),
    "terrain": ("/terrain/ground_truth", "std_msgs/msg/String"),
}
DRIVERS = ("wander", "excite", "zero", "track:line", "track:circle", "track:figure8", "track:sine")
KIND_OF_DRIVER = {"wander": "perception", "excite": "excitation", "zero": "perception"}


@dataclass(frozen=True)
class RecorderSettings:
    """How logs are written (conf/sim/recorder.yaml)."""

    chunk_size: int | None = None
    """Bytes of messages per MCAP chunk before compression; None: the mcap library's default.
    A damaged chunk loses its own messages only, so smaller chunks lose less."""

    def __post_init__(self) -> None:
        if self.chunk_size is not None and self.chunk_size < 1024:
            raise ConfigError(
                f"chunk_size: must be at least 1024 bytes or null, got {self.chunk_size}"
            )

    def writer_chunk_size(self) -> int:
        """The chunk size handed to the MCAP writer (the library's default when unset)."""
        if self.chunk_size is not None:
            return self.chunk_size

        from mcap.writer import Writer

        return int(inspect.signature(Writer).parameters["chunk_size"].default)


def load_recorder_settings(path: str | os.PathLike[str] | None = None) -> RecorderSettings:
    """Load the recorder settings from ``path`` (default conf/sim/recorder.yaml)."""
    path = Path(path) if path is not None else conf_path("sim", "recorder.yaml")
    data = load_yaml(path)
    return from_dict(RecorderSettings, data if data is not None else {}, str(path))


@dataclass
class RecordResult:
    """What ``record`` wrote."""

    path: Path
    world: str
    kind: str
    seed: int
    duration_s: float
    terrains: list[str]
    frames: int
    counts: dict[str, int] = field(default_factory=dict)
    rollout: Rollout | None = None


def make_driver(name: str, robot: Robot, world: World, seed: int, speed: float = 0.4) -> Driver:
    """A built-in driver by name (see DRIVERS); unknown names list the valid ones."""
    ds = seed_for(seed, 99)
    if name == "wander":
        return WanderDriver(robot, world.bounds, seed=ds)
    if name == "excite":
        return ExcitationDriver(robot, world.bounds, seed=ds)
    if name == "zero":
        return ZeroDriver()
    if name.startswith("track:"):
        path = reference_path(name.split(":", 1)[1], start=world.start)
        return PurePursuitDriver(robot, path, speed=speed)
    raise ConfigError(f"unknown driver {name!r}; valid drivers: {', '.join(DRIVERS)}")


def record(
    world: World | str,
    out: str | os.PathLike[str],
    duration_s: float = 30.0,
    seed: int = 0,
    driver: str | Driver = "wander",
    camera: bool = True,
    imu: bool = True,
    force: bool = False,
    robot: Robot | None = None,
    kind: str | None = None,
    start_pose=None,
    progress: Callable[[float], None] | None = None,
    settings: RecorderSettings | None = None,
) -> RecordResult:
    """Simulate and write one MCAP log to ``out`` (atomically; refuses to overwrite unless
    ``force``). Same arguments and seed -> the same decoded messages. ``settings``: how the
    file is written (default conf/sim/recorder.yaml)."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    out = Path(out)
    check_overwrite(out, force)
    chunk_size = (settings or load_recorder_settings()).writer_chunk_size()
    sim = Simulator(world, robot=robot, seed=seed, imu=imu, camera=camera)
    robot, world = sim.robot, sim.world
    driver_name = (
        driver
        if isinstance(driver, str)
        else (getattr(driver, "name", None) or type(driver).__name__)
    )
    drv = make_driver(driver, robot, world, seed) if isinstance(driver, str) else driver
    if kind is None:
        kind = KIND_OF_DRIVER.get(driver_name, "tracking")
    if kind not in ("perception", "excitation", "tracking"):
        raise ConfigError(f"kind: {kind!r} is not one of perception, excitation, tracking")
    ro = sim.run(
        drv,
        duration_s,
        start_pose=start_pose,
        keep_history=True,
        progress=(lambda t: progress(0.5 * t)) if progress else None,
    )
    hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
    n_hist = len(hist["t"])
    terr_idx = hist["terrain"].astype(int)
    names = world.terrain_names

    events: list[tuple[int, int, str, int]] = []  # (time ns, priority, topic key, index)

    ns = stamp_ns

    events.append((START_NS, 0, "tf_static", 0))
    imu_data = None
    if imu:
        profiles = make_profiles(world, robot, sim.rngs["profile"])
        imu_data = simulate_imu(hist, world, robot, profiles, sim.rngs["imu"])
        events += [(ns(t), 3, "imu", i) for i, t in enumerate(imu_data.t)]
    for i, t in enumerate(ro.t):
        events.append((ns(t), 4, "pwm", i))
        if not math.isnan(ro.cmd[i, 0]):
            events.append((ns(t), 4, "cmd_vel", i))
    events += [(ns(t), 4, "plan", i) for i, (t, _) in enumerate(ro.plans)]
    odom_every = max(1, round(robot.rates.physics_hz / robot.rates.odom_hz))
    events += [(ns(hist["t"][i]), 2, "odom", i) for i in range(0, n_hist, odom_every)]
    frame_idx: list[int] = []
    if camera:
        frame_idx = frame_indices(hist["t"][-1], n_hist, robot)
        for k, i in enumerate(frame_idx):
            events += [
                (ns(hist["t"][i]), 5, "camera_info", k),
                (ns(hist["t"][i]), 6, "image", k),
                (ns(hist["t"][i]), 1, "terrain", i),
            ]
    else:  # no camera: the ground truth at 1 Hz
        events += [
            (ns(hist["t"][i]), 1, "terrain", i)
            for i in range(0, n_hist, int(robot.rates.physics_hz))
        ]
    change = np.nonzero(np.diff(terr_idx))[0] + 1
    events += [(ns(hist["t"][i]), 1, "terrain", i) for i in np.concatenate([[0], change])]
    events = sorted(set(events))

    renderer = None
    if camera:
        from vinet_lightning.sim.camera import GroundRenderer

        renderer = GroundRenderer(
            world, robot, sim.rngs["texture"], sim.rngs["lighting"], sim.rngs["camera"]
        )
        cam_info = renderer.cam.camera_info()

    rng_odom = odom_rng(seed)
    counts: dict[str, int] = {}
    terrains_seen = [names[k] for k in sorted(set(terr_idx.tolist()))]
    with atomic_path(out) as tmp, tmp.open("wb") as fh:
        writer = Writer(fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        schemas = {
            key: writer.register_msgdef(typ, MSGDEFS[typ]) for key, (_, typ) in TOPICS.items()
        }
        writer.add_metadata(
            "vinet_sim",
            {
                "world": world.name,
                "seed": str(seed),
                "terrains": ",".join(terrains_seen),
                "kind": kind,
                "driver": driver_name,
                "duration_s": f"{hist['t'][-1]:.3f}",
                "sim_version": SIM_VERSION,
            },
        )
        n_events = len(events)
        for j, (t_ns, _, key, i) in enumerate(events):
            if key == "camera_info":
                msg = {"header": ros_header(t_ns, "camera_optical_frame"), **cam_info}
            elif key == "image":
                h = frame_idx[i]
                rgb = renderer.render(
                    hist["t"][h], hist["x"][h], hist["y"][h], hist["yaw"][h], hist["v"][h]
                )
                msg = {
                    "header": ros_header(t_ns, "camera_optical_frame"),
                    "format": "jpeg",
                    "data": encode_jpeg(rgb, robot.camera.jpeg_quality, i),
                }
            else:
                msg = _message(key, i, t_ns, hist, ro, imu_data, robot, names, rng_odom)
            topic = TOPICS[key][0]
            writer.write_message(
                topic,
                schemas[key],
                msg,
                log_time=t_ns,
                publish_time=t_ns,
                sequence=counts.get(topic, 0),
            )
            counts[topic] = counts.get(topic, 0) + 1
            if progress and j % 500 == 0:
                progress(0.5 * duration_s * (1 + j / n_events))
        writer.finish()
    if progress:
        progress(duration_s)
    return RecordResult(
        path=out,
        world=world.name,
        kind=kind,
        seed=seed,
        duration_s=float(hist["t"][-1]),
        terrains=terrains_seen,
        frames=len(frame_idx),
        counts=counts,
        rollout=ro,
    )


def _message(key, i, t_ns, hist, ro: Rollout, imu_data, robot: Robot, names, rng):
    """The message dict for one event (camera messages are built by the caller)."""
    if key == "imu":
        return imu_message(t_ns, imu_data.accel[i], imu_data.gyro[i], imu_data.quat[i], robot)
    if key == "odom":
        return odom_message(t_ns, hist, i, robot, rng)
    if key == "pwm":
        return pwm_message(t_ns, ro.pwm[i, 0], ro.pwm[i, 1])
    if key == "cmd_vel":
        return cmd_vel_message(ro.cmd[i, 0], ro.cmd[i, 1])
    if key == "terrain":
        return {"data": names[int(hist["terrain"][i])]}
    if key == "plan":
        return path_message(t_ns, ro.plans[i][1])
    if key == "tf_static":
        return {"transforms": static_transforms(t_ns, robot)}
    raise UserError(f"internal: no message for {key}")
