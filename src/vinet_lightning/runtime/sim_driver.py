"""The runtime's loop as a simulator driver: the sim's live sensors in, the loop's PWM out.

A ``Simulator.run`` driver (``reset``, ``command(t, odom)``, ``wants_sensors``,
``attach_sensors``): each control tick hands the loop the camera frames, IMU samples, odometry
and applied PWM that have become final since the last tick (the same values the recorder writes),
steps the loop against a time-parametrised reference, and returns its PWM (and cmd_vel). So the
simulator runs the very loop the robot runs, from the bundle alone; closed-loop courses can drive
it like any other driver.
"""

from __future__ import annotations

import types

import numpy as np

from vinet_lightning.logs.streams import yaw_from_quaternions
from vinet_lightning.preprocess.geometry import Camera, StaticTf
from vinet_lightning.runtime.loop import Reference, RuntimeLoop, StepOutput
from vinet_lightning.runtime.robot_bundle import RobotBundle
from vinet_lightning.runtime.settings import RuntimeSettings
from vinet_lightning.sim.drivers import Command
from vinet_lightning.sim.sensors import START_NS, stamp_ns

__all__ = ["RuntimeDriver", "course_reference", "live_camera"]

_IMAGE_TYPE = "sensor_msgs/msg/CompressedImage"


def live_camera(live, base: str = "base_link") -> tuple[Camera, np.ndarray | None]:
    """The camera model and the IMU's mounting rotation (base <- imu; None without one) of a
    simulator run's live sensors, from their /tf_static and CameraInfo."""
    tf = StaticTf()
    for tr in live.static_transforms():
        x, q = tr["transform"]["translation"], tr["transform"]["rotation"]
        tf.add(
            tr["header"]["frame_id"],
            tr["child_frame_id"],
            (x["x"], x["y"], x["z"]),
            (q["x"], q["y"], q["z"], q["w"]),
        )
    ci = live.camera_info()
    m = tf.lookup("camera_optical_frame", base)
    cam = Camera(
        int(ci["width"]),
        int(ci["height"]),
        np.array(tuple(ci["k"]), float).reshape(3, 3),
        np.array(tuple(ci["d"]), float),
        m[:3, :3],
        m[:3, 3],
    )
    m_bi = tf.lookup(base, "imu_link")
    return cam, (m_bi[:3, :3] if m_bi is not None else None)


class RuntimeDriver:
    """Drive the simulated robot with the runtime loop along ``reference``."""

    wants_sensors = True

    def __init__(
        self,
        rb: RobotBundle,
        settings: RuntimeSettings,
        reference: Reference,
        name: str = "runtime",
        sink=None,
        say=None,
    ) -> None:
        """``sink``: a ``runtime.mcap_log.McapSink`` for every step, prediction and event;
        ``say``: a print function for the events as they happen."""
        self.rb, self.settings, self.reference, self.name = rb, settings, reference, name
        self.sink, self.say = sink, say
        self.loop: RuntimeLoop | None = None
        self.steps: list[StepOutput] = []
        self._perception = None

    def attach_sensors(self, live) -> None:
        """The run's live sensors (called by ``Simulator.run`` before ``reset``)."""
        self.cam, self.r_bi = live_camera(live)
        self.live = live

    def reset(self, state) -> None:
        """A new run: a fresh loop (perception model loaded once, reused across runs)."""
        self.loop = RuntimeLoop(self.rb, self.settings, self.r_bi, perception=self._perception)
        self._perception = self.loop.perception
        if self.sink is not None:
            self.loop.events.sinks.append(self.sink.event)
            self.loop.on_prediction = self.sink.prediction
        if self.say is not None:
            t0 = START_NS * 1e-9  # the messages' time base: sim time 0
            self.loop.events.sinks.append(
                lambda ev: self.say(f"t=+{ev.t - t0:7.2f} s  {ev.kind:<18} {ev.detail}")
            )
        self.steps = []
        self._n = {"imu": 0, "odom": 0, "pwm": 0, "frames": 0}

    def command(self, t: float, odom):
        """One control tick: new messages → the loop's step → the PWM to apply."""
        live, loop, n = self.live, self.loop, self._n
        ready = live.ready_s()
        if ready >= 0:
            i_ns, acc, gyr = live.imu(ready)
            if len(i_ns) > n["imu"]:
                k = n["imu"]
                loop.on_imu(i_ns[k:] * 1e-9, np.column_stack([acc[k:], gyr[k:]]))
                n["imu"] = len(i_ns)
            o_ns, o = live.odom(ready)
            yaw = yaw_from_quaternions(o[:, 2], o[:, 3], o[:, 4], o[:, 5])
            for j in range(n["odom"], len(o_ns)):
                loop.on_odom(o_ns[j] * 1e-9, o[j, 0], o[j, 1], yaw[j], o[j, 6], o[j, 7])
            n["odom"] = len(o_ns)
            p_ns, duty = live.pwm(ready)
            for j in range(n["pwm"], len(p_ns)):
                loop.on_pwm(p_ns[j] * 1e-9, duty[j])
            n["pwm"] = len(p_ns)
            frames = live.frames(ready)
            for f in frames[n["frames"] :]:
                msg = types.SimpleNamespace(format="jpeg", data=f.jpeg)
                loop.on_frame(f.stamp_ns * 1e-9, msg, _IMAGE_TYPE, self.cam)
            n["frames"] = len(frames)
        # the loop's clock is the messages' (log) time base; the reference is the sim's time
        t_log = stamp_ns(t) * 1e-9
        out = loop.step(t_log, np.array([odom.x, odom.y, odom.yaw]), self.reference, t_ref=t)
        self.steps.append(out)
        if self.sink is not None:
            self.sink.step(out)
        return Command(pwm=out.pwm, cmd_vel=(float(out.u[0]), float(out.u[1])))


def course_reference(course: str, reference: str | None = None):
    """(world name, placed Reference, reference name, settle_s) of a course file
    (conf/sim/courses/<name>.yaml or a path: the file ``nav navigate`` reads)."""
    from pathlib import Path

    from vinet_lightning.config import conf_path, from_dict, load_yaml
    from vinet_lightning.control.reference import ReferenceSpec, make_reference
    from vinet_lightning.errors import ConfigError

    path = Path(course)
    if path.suffix not in (".yaml", ".yml"):
        path = conf_path("sim", "courses", f"{course}.yaml")
    if not path.is_file():
        names = sorted(p.stem for p in conf_path("sim", "courses").glob("*.yaml"))
        raise ConfigError(f"unknown course {course!r}; valid: {', '.join(names)} (or a path)")
    data = load_yaml(path) or {}
    refs = data.get("references") or {}
    name = reference or next(iter(refs), None)
    if name not in refs:
        raise ConfigError(f"{path}: no reference {name!r}; it has {', '.join(refs) or 'none'}")
    spec = from_dict(ReferenceSpec, refs[name], f"{path}: references.{name}")
    start = tuple(data.get("start", (0.0, 0.0, 0.0)))
    ref = make_reference(spec, name).transformed(*start)
    return str(data["world"]), ref, name, float(data.get("settle_s", 1.0))
