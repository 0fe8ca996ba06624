"""The ROS node's core, transport-free: ROS messages in, the loop's outputs out as message dicts.

Both ROS transports are thin shells around it: the rclpy adapter (``runtime/ros_node.py``) and
the Cyclone DDS node (``runtime/dds_node.py``) subscribe to :meth:`NodeCore.inputs`, hand every
message to :meth:`NodeCore.on_message` and call :meth:`NodeCore.tick` at the bundle's control
rate; :meth:`NodeCore.tick` returns what to publish. It runs the very loop that replay and sim
run (``runtime/loop.py``), with the same fault handling, and adds what only a live node meets:

- **mounts first**: the loop is built once the IMU's and the camera's mounts are known, from
  ``/tf_static`` or the topic map's ``imu_extrinsics`` / ``camera_extrinsics`` /
  ``camera_intrinsics`` fallbacks (a fallback is taken only after ``mount_wait_s`` without the
  transform); IMU samples that arrive before are kept and fed, rotated, once the loop exists
  (an IMU before /tf_static is never left in its own axes);
- **safe stop while inputs are missing or stale**: zero PWM and zero cmd_vel each tick while
  the loop cannot run (mounts unknown, no odometry, no plan) or odometry is stale (its stamps
  have not advanced for ``sensor_timeout_s``: a frozen or silent localisation is a fault,
  ``odom_stale`` … ``odom_recovered``); the camera and IMU faults are the loop's own;
- **message types from the topic map** (:func:`input_types`); a message of another type, or one
  that cannot be read, is a counted fault event (``wrong_type``, ``bad_message``), never a crash;
- **notes logged**: the bundle's notes at start, each reason for waiting once.
"""

from __future__ import annotations

import math
import types
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from vinet_lightning.logs.streams import field_getter
from vinet_lightning.logs.topics import STREAM_TYPES, TopicMap
from vinet_lightning.preprocess.geometry import Camera, StaticTf, quat_to_matrix
from vinet_lightning.runtime import messages as M
from vinet_lightning.runtime.events import Event, EventLog
from vinet_lightning.runtime.loop import RuntimeLoop, StepOutput
from vinet_lightning.runtime.perception_worker import PerceptionWorker
from vinet_lightning.runtime.replay import PathReference
from vinet_lightning.runtime.robot_bundle import RobotBundle
from vinet_lightning.runtime.settings import RuntimeSettings

__all__ = ["COMMANDS", "LATCHED", "OUTPUTS", "NodeCore", "input_types", "message_type"]

#: what the node publishes: key -> (ROS topic, ROS type); ``tick`` returns the first six, the
#: node shell publishes LabelInfo (latched: :data:`LATCHED`) and /diagnostics
OUTPUTS: dict[str, tuple[str, str]] = {
    "cmd_pwm": ("/cmd_pwm", "vinet_msgs/msg/TrackPwm"),
    "cmd_vel": ("/cmd_vel", "geometry_msgs/msg/Twist"),
    "classification": ("/terrain/classification", "vision_msgs/msg/Classification"),
    "active": ("/controller/active", "std_msgs/msg/String"),
    "plan": ("/runtime/plan", "nav_msgs/msg/Path"),
    "events": ("/runtime/events", "std_msgs/msg/String"),
    "label_info": ("/terrain/label_info", "vision_msgs/msg/LabelInfo"),
    "diagnostics": ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
}
#: outputs a late joiner still receives (transient local, depth 1)
LATCHED = frozenset({"label_info"})
#: the outputs that command motion (only while the node is active)
COMMANDS = ("cmd_pwm", "cmd_vel")
_STREAMS = ("tf_static", "camera_info", "image", "imu", "odom", "pwm", "plan")
_IMU_KEEP = 4096  # IMU samples kept while the mounts are unknown (20 s at 200 Hz)
_ODOM_KEEP = 256


def input_types(
    tmap: TopicMap,
    image_type: str | None = None,
    pwm_type: str = "vinet_msgs/msg/TrackPwm",
    pwm_self: bool | None = None,
) -> dict[str, tuple[str, str]]:
    """stream -> (topic, ROS type) of what the node subscribes to, from the topic map: the
    first accepted type of each stream (``logs/topics.STREAM_TYPES``); the image's is
    ``image_type`` or, by ROS convention, CompressedImage for a topic ending in ``compressed``
    and raw Image otherwise; the PWM topic's is ``pwm_type`` (its fields: ``pwm_fields``). The
    PWM topic is left out with ``pwm_self`` (default: when it is the node's own ``/cmd_pwm``):
    the node then feeds back what it sends."""
    if pwm_self is None:
        pwm_self = tmap.pwm == OUTPUTS["cmd_pwm"][0]
    out = {}
    for s in _STREAMS:
        topic = getattr(tmap, s)
        if not topic or (s == "pwm" and pwm_self):
            continue
        if s == "image":
            typ = image_type or (
                "sensor_msgs/msg/CompressedImage"
                if topic.rstrip("/").endswith("compressed")
                else "sensor_msgs/msg/Image"
            )
            if typ not in STREAM_TYPES["image"]:
                from vinet_lightning.errors import ConfigError

                raise ConfigError(
                    f"image type {typ!r}: use one of {', '.join(STREAM_TYPES['image'])}"
                )
        elif s == "pwm":
            typ = pwm_type
        else:
            typ = STREAM_TYPES[s][0]
        out[s] = (topic, typ)
    return out


def message_type(msg: Any) -> str | None:
    """The ROS type name of a message object (rclpy's, rosbags', a DDS IdlStruct), if it says."""
    t = getattr(msg, "__msgtype__", None)  # rosbags
    if isinstance(t, str):
        return t
    t = getattr(type(msg), "__idl_typename__", None)  # cyclonedds: pkg::msg::dds_::Name_
    if isinstance(t, str) and "::dds_::" in t:
        pkg, _, _, name = t.split("::")
        return f"{pkg}/msg/{name.rstrip('_')}"
    mod = type(msg).__module__.split(".")  # rclpy: sensor_msgs.msg._imu.Imu
    if len(mod) >= 2 and mod[1] == "msg":
        return f"{mod[0]}/msg/{type(msg).__name__}"
    return None


@dataclass
class _Waiting:
    reasons: tuple[str, ...] = ()


class NodeCore:
    """``on_message(stream, msg, now)`` per message, ``tick(now)`` per control period → a list
    of (output key, message dict) to publish (:data:`OUTPUTS`). Never raises on a message."""

    def __init__(
        self,
        rb: RobotBundle,
        settings: RuntimeSettings,
        tmap: TopicMap,
        image_type: str | None = None,
        log: Callable[[str], None] | None = None,
        mount_wait_s: float = 1.0,
        perception: Any = None,
        pwm_self: bool | None = None,
        threaded: bool = False,
    ) -> None:
        """``pwm_self``: the loop's PWM input is what the node publishes, not a topic (default:
        when the topic map's PWM topic is the node's own /cmd_pwm); see :func:`input_types`.
        ``threaded``: perception in a thread of its own (``runtime/perception_worker.py``): a
        tick takes the newest finished prediction and never waits for a frame."""
        self.rb, self.settings, self.tmap = rb, settings, tmap
        self.types = input_types(tmap, image_type, pwm_self=pwm_self)
        self.log = log or (lambda s: None)
        self.mount_wait_s = mount_wait_s
        self.threaded = threaded
        self.worker: PerceptionWorker | None = None
        self.events = EventLog()
        self.events.sinks.append(self._event)
        self.outbox: list[tuple[str, dict]] = []
        self.loop: RuntimeLoop | None = None
        self.tf = StaticTf()
        self.info: Any = None
        self.cam: Camera | None = None
        self.r_bi: np.ndarray | None = None
        self.imu_frame: str | None = None
        self.cam_frame: str | None = None  # the images' frame_id
        self.reference: PathReference | None = None
        self.pose: np.ndarray | None = None
        self.self_pwm = "pwm" not in self.types and bool(tmap.pwm) and rb.pwm_fields > 0
        self._pwm_get = [field_getter(f) for f in tmap.pwm_fields]
        # the model is loaded (and warmed up) now, not when the first messages are waiting
        self._perception = perception or RuntimeLoop(rb, settings, None).perception
        self._imu_buf: deque = deque(maxlen=_IMU_KEEP)
        self._odom_buf: deque = deque(maxlen=_ODOM_KEEP)
        self._first: dict[str, float] = {}  # stream -> arrival of its first message
        self._odom_t = -math.inf  # newest odometry stamp
        self._odom_fresh = -math.inf  # arrival of the newest odometry stamp
        self._odom_stale = False
        self._waiting = _Waiting()
        for n in rb.notes:
            self.log(f"note: {n}")
        if self.self_pwm:
            self.log(
                f"note: {tmap.pwm} is this node's own output: the loop's PWM input is what "
                "it publishes"
            )

    # -- inputs ----------------------------------------------------------------------------
    def inputs(self) -> dict[str, tuple[str, str]]:
        """stream -> (topic, ROS type) to subscribe to."""
        return dict(self.types)

    def on_message(self, stream: str, msg: Any, now: float) -> None:
        """One received message of ``stream`` (a key of :meth:`inputs`) at time ``now``."""
        topic, want = self.types.get(stream, (stream, None))
        got = message_type(msg)
        if want is not None and got is not None and got != want:
            self.events.add(now, "wrong_type", f"{topic}: got {got}, the topic map says {want}")
            return
        lat = self.loop.latency if self.loop is not None else None
        t0 = lat.start() if lat is not None else 0.0
        self._first.setdefault(stream, now)
        try:
            getattr(self, f"_on_{stream}")(msg, now)
        except Exception as exc:  # a message we cannot read: counted, the node goes on
            self.events.add(now, "bad_message", f"{topic}: {type(exc).__name__}: {exc}")
        if lat is not None:
            lat.since("ingest", t0)

    def _on_tf_static(self, msg: Any, now: float) -> None:
        self.tf.add_messages([(0, msg)])

    def _on_camera_info(self, msg: Any, now: float) -> None:
        if not any(float(v) for v in msg.k):
            raise ValueError("all-zero K matrix")
        self.info = msg

    def _on_imu(self, msg: Any, now: float) -> None:
        t, v = M.stamp_s(msg), M.imu_sample(msg)
        if self.imu_frame is None:
            self.imu_frame = str(msg.header.frame_id).lstrip("/") or self.tmap.base_frame
        if self.loop is None:
            self._imu_buf.append((t, v))
        else:
            self.loop.on_imu(np.array([t]), v[None])

    def _on_odom(self, msg: Any, now: float) -> None:
        t = M.stamp_s(msg)
        row = (t, *M.odom_sample(msg))
        if t > self._odom_t:
            self._odom_t, self._odom_fresh = t, now
            self.pose = np.array(row[1:4])
        if self.loop is None:
            self._odom_buf.append(row)
        else:
            self.loop.on_odom(*row)

    def _on_pwm(self, msg: Any, now: float) -> None:
        if self.loop is not None:
            self.loop.on_pwm(M.stamp_s(msg), [float(g(msg)) for g in self._pwm_get])

    def _on_image(self, msg: Any, now: float) -> None:
        if self.cam_frame is None:
            self.cam_frame = str(getattr(msg.header, "frame_id", "") or "").lstrip("/")
        if self.loop is None or self.cam is None:
            self.events.count("frames_before_start")
            return
        if isinstance(getattr(msg, "data", None), list):  # DDS: sequence<uint8> as a list
            msg = types.SimpleNamespace(**{k: getattr(msg, k) for k in vars(msg)})
            msg.data = bytes(msg.data)
        self.loop.on_frame(M.stamp_s(msg), msg, self.types["image"][1], self.cam)

    def _on_plan(self, msg: Any, now: float) -> None:
        self.reference = PathReference(M.path_reference_rows(msg))

    # -- mounts ----------------------------------------------------------------------------
    def _mounts(self, now: float) -> list[str]:
        """Resolve the IMU rotation and the camera model; the reasons still missing."""
        tm, why = self.tmap, []
        waited = {s: now - t >= self.mount_wait_s for s, t in self._first.items()}
        if self.r_bi is None:
            if self.imu_frame is None:
                why.append(f"no IMU on {tm.imu}")
            else:
                m = self.tf.lookup(tm.base_frame, self.imu_frame)
                if m is not None:
                    self.r_bi = m[:3, :3]
                elif tm.imu_extrinsics is not None and waited.get("imu"):
                    self.r_bi = quat_to_matrix(*tm.imu_extrinsics.quat_xyzw)
                    self.log(
                        f"note: no transform {tm.base_frame} -> {self.imu_frame} on "
                        f"{tm.tf_static}: the topic map's imu_extrinsics"
                    )
                else:
                    why.append(
                        f"IMU mount: no transform {tm.base_frame} -> {self.imu_frame} on "
                        f"{tm.tf_static} (publish it, or set imu_extrinsics in the topic "
                        "map)"
                    )
        if self.cam is None and "image" in self.types:
            why += self._camera(waited)
        return why

    def _camera(self, waited: dict[str, bool]) -> list[str]:
        tm = self.tmap
        if self.info is not None:
            w, h = int(self.info.width), int(self.info.height)
            k = np.asarray(self.info.k, float).reshape(3, 3)
            d = np.asarray(self.info.d, float)
            frame = str(self.info.header.frame_id).lstrip("/") or self.cam_frame or ""
        elif tm.camera_intrinsics is not None and waited.get("image"):
            ci = tm.camera_intrinsics
            w, h = ci.width, ci.height
            k, d = np.asarray(ci.k, float).reshape(3, 3), np.asarray(ci.d, float)
            frame = self.cam_frame or ""
        else:
            return [
                f"camera model: no CameraInfo on {tm.camera_info} (or camera_intrinsics in "
                "the topic map)"
            ]
        m = self.tf.lookup(frame, tm.base_frame) if frame else None
        if m is None:
            if tm.camera_extrinsics is None or not waited.get("image", waited.get("camera_info")):
                return [
                    f"camera mount: no transform {tm.base_frame} -> {frame or '(camera)'} on "
                    f"{tm.tf_static} (publish it, or set camera_extrinsics in the topic map)"
                ]
            e = tm.camera_extrinsics
            mb = np.eye(4)
            mb[:3, :3], mb[:3, 3] = quat_to_matrix(*e.quat_xyzw), e.xyz
            m = np.linalg.inv(mb)
        self.cam = Camera(w, h, k, d, m[:3, :3], m[:3, 3])
        return []

    def _build(self) -> None:
        loop = RuntimeLoop(self.rb, self.settings, self.r_bi, perception=self._perception)
        loop.events = self.events
        self.loop = loop
        if self._imu_buf:
            t = np.array([a for a, _ in self._imu_buf])
            loop.on_imu(t, np.stack([b for _, b in self._imu_buf]))
            self._imu_buf.clear()
        for row in self._odom_buf:
            loop.on_odom(*row)
        self._odom_buf.clear()
        if self.self_pwm:
            loop.on_pwm(
                self._odom_t if self._odom_t > -math.inf else 0.0, [0.0] * self.rb.pwm_fields
            )
        loop.on_prediction = lambda p: self.outbox.append(
            ("classification", M.classification_message(p))
        )
        if self.threaded:
            self.worker = PerceptionWorker(
                loop.run_job, on_skip=lambda: self.events.count("frames_skipped")
            )
            loop.worker = self.worker

    def label_info(self, now: float) -> dict:
        """vision_msgs/LabelInfo of the bundle's classes (the names of the class ids)."""
        return M.label_info_message(now, self.rb.class_names)

    @property
    def waiting(self) -> tuple[str, ...]:
        """Why the loop cannot run now (empty: it runs)."""
        return self._waiting.reasons

    def close(self) -> None:
        """Stop the perception thread, if any."""
        if self.worker is not None:
            self.worker.close()

    # -- the control tick ------------------------------------------------------------------
    def tick(
        self, now: float, commanding: bool = True
    ) -> tuple[StepOutput | None, list[tuple[str, dict]]]:
        """One control period at ``now`` (the node's clock, the messages' time base): the step's
        output (status ``waiting``: a safe stop for missing inputs) and the messages to publish.
        Not ``commanding`` (a managed node not active): no step and no command, status
        ``inactive``; the inputs are still taken in, so activating finds the loop ready."""
        why = self._mounts(now) if self.loop is None else []
        if not why and self.loop is None:
            self._build()
            self.log("loop started: IMU and camera mounts known")
        if self.pose is None:
            why.append(f"no odometry on {self.tmap.odom}")
        elif now - self._odom_fresh >= self.settings.sensor_timeout_s:
            if not self._odom_stale:
                self._odom_stale = True
                self.events.add(
                    now,
                    "odom_stale",
                    f"{self.tmap.odom}: no new stamp for {now - self._odom_fresh:.2f} s",
                )
            why.append("odometry stale")
        elif self._odom_stale:
            self._odom_stale = False
            self.events.add(now, "odom_recovered", "")
        if self.reference is None:
            why.append(f"no plan on {self.tmap.plan}" if self.tmap.plan else "no plan topic")
        self._note_waiting(now, why)
        out = None
        lat = self.loop.latency if self.loop is not None else None
        if not commanding:
            active = self.loop.active if self.loop is not None else self.rb.scheduler.fallback
            out = StepOutput(now, "stop", active, np.zeros(2), (0.0, 0.0), "inactive", None, None)
            if self.loop is not None and self.self_pwm:
                self.loop.on_pwm(now, [0.0] * self.rb.pwm_fields)
            msgs = [*self.outbox, ("active", {"data": out.active})]
            self.outbox = []
            return out, msgs
        if why:
            active = self.loop.active if self.loop is not None else self.rb.scheduler.fallback
            out = StepOutput(now, "stop", active, np.zeros(2), (0.0, 0.0), "waiting", None, None)
            if self.loop is not None and self.self_pwm:
                self.loop.on_pwm(now, [0.0] * self.rb.pwm_fields)
            self.events.count("ticks_stopped")
        else:
            out = self.loop.step(now, self.pose, self.reference)
            if self.self_pwm:
                self.loop.on_pwm(now, list(out.pwm))
        t0 = lat.start() if lat is not None else 0.0
        msgs = [
            *self.outbox,
            ("cmd_pwm", M.track_pwm_message(now, out.pwm)),
            ("cmd_vel", M.twist_message(out.u)),
            ("active", {"data": out.active}),
        ]
        if out.plan is not None:
            msgs.append(("plan", M.path_message(now, out.plan, "odom")))
        self.outbox = []
        if lat is not None:
            lat.since("output", t0)
        return out, msgs

    def _note_waiting(self, now: float, why: list[str]) -> None:
        w = tuple(why)
        if w == self._waiting.reasons:
            return
        if w:
            self.events.add(now, "waiting", "; ".join(w))
        elif self._waiting.reasons:
            self.events.add(now, "inputs_ready", "")
        self._waiting.reasons = w

    def _event(self, ev: Event) -> None:
        self.log(f"{ev.kind} {ev.detail}".rstrip())
        self.outbox.append(("events", M.event_message(ev.t, ev.kind, ev.detail)))
