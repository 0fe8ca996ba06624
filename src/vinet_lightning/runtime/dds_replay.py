"""Publish a recorded log's topics on DDS at real rate, as ROS 2 topics (``runtime --replay LOG
--publish``): a robot's sensors played back into a live ROS 2 graph or into the DDS node.

Every stream of the topic map (camera, camera info, /tf_static, IMU, odometry, PWM) is published
in log-time order at ``rate`` times real time, header stamps moved to the wall clock of the
replay (as a live robot would stamp them: ``t_wall = start + (t_log - t_log0) / rate``), so that
a node running on the wall clock sees fresh data. The log's own odometry path is published on
the plan topic once a second (the reference the robot drove, as the replay's loop tracks it).
Nothing is published before every writer has matched a reader, up to ``wait_s``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vinet_lightning.logs.reader import read_log
from vinet_lightning.logs.streams import extract_streams
from vinet_lightning.logs.topics import TopicMap, load_topic_map
from vinet_lightning.msgs import ros_header
from vinet_lightning.runtime.dds_bus import DdsBus
from vinet_lightning.runtime.dds_types import make_message, message_dict

__all__ = ["PublishResult", "publish_log", "reference_path"]

_PROFILE = {"image": "sensor", "camera_info": "sensor", "imu": "sensor", "odom": "sensor",
            "tf_static": "static", "pwm": "default", "plan": "default"}  # fmt: skip
_STREAMS = ("tf_static", "camera_info", "image", "imu", "odom", "pwm")


@dataclass
class PublishResult:
    """What was published: messages per stream, the wall/log time offset, skipped spans."""

    counts: dict[str, int] = field(default_factory=dict)
    t_log0: float = 0.0  # log time (s) of the first message
    t_wall0: float = 0.0  # wall time (s) it was published at
    rate: float = 1.0

    def wall(self, t_log: float) -> float:
        """The wall-clock stamp a log time was published with."""
        return self.t_wall0 + (t_log - self.t_log0) / self.rate


def _shift(d, dt_ns: int, scale: float, t0_ns: int):
    """Move every ``stamp`` (sec, nanosec) in a message dict to the replay's wall clock."""
    if isinstance(d, dict):
        st = d.get("stamp")
        if isinstance(st, dict) and "sec" in st:
            ns = int(st["sec"]) * 1_000_000_000 + int(st["nanosec"])
            if ns > 0:  # a zero stamp (e.g. static transforms) stays "latest available"
                ns = t0_ns + dt_ns + round((ns - t0_ns) / scale)
            d["stamp"] = {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}
        for v in d.values():
            _shift(v, dt_ns, scale, t0_ns)
    elif isinstance(d, list) and d and isinstance(d[0], dict):
        for v in d:
            _shift(v, dt_ns, scale, t0_ns)
    return d


def reference_path(odom: np.ndarray, frame_id: str = "odom") -> dict:
    """nav_msgs/Path (dict) of odometry rows t, x, y, yaw, …, each pose stamped with its time."""
    poses = []
    for t, x, y, yaw, *_ in odom:
        poses.append(
            {
                "header": ros_header(round(t * 1e9), frame_id),
                "pose": {
                    "position": {"x": float(x), "y": float(y), "z": 0.0},
                    "orientation": {
                        "x": 0.0,
                        "y": 0.0,
                        "z": float(np.sin(yaw / 2)),
                        "w": float(np.cos(yaw / 2)),
                    },
                },
            }
        )
    return {"header": ros_header(round(odom[0, 0] * 1e9), frame_id), "poses": poses}


def publish_log(
    log_path: str | Path,
    topics: str | Path | TopicMap | None = None,
    out_topics: str | Path | TopicMap | None = None,
    domain_id: int = 0,
    rate: float = 1.0,
    wait_s: float = 10.0,
    blackout: dict[str, tuple[float, float]] | None = None,
    say: Callable[[str], None] | None = print,
    bus: DdsBus | None = None,
    wait_for: tuple[str, ...] = ("imu", "odom"),
    duration_s: float | None = None,
) -> PublishResult:
    """Publish ``log_path`` (topics read by ``topics``, published under ``out_topics``, default
    the same) on DDS domain ``domain_id``; ``blackout`` {camera|imu: (start, end)} s from the
    log's start silences a sensor (the replay's drill); ``duration_s``: only the log's first
    seconds. Returns when the log is done."""
    tin = load_topic_map(topics)
    tout = load_topic_map(out_topics) if out_topics is not None else tin
    log = read_log(Path(log_path), set(tin.streams().values()))
    st = extract_streams(log, tin, require=("odom",))
    own = bus is None
    bus = bus or DdsBus(domain_id)
    items: list[tuple[int, str, object]] = []
    for s in _STREAMS:
        src, dst = getattr(tin, s), getattr(tout, s)
        if not src or not dst or src not in log.messages:
            continue
        typ = log.types[src]
        bus.writer(s, dst, typ, _PROFILE[s])
        for t, m in log.messages[src]:
            items.append((int(t), s, m))
    if tout.plan:
        bus.writer("plan", tout.plan, "nav_msgs/msg/Path", "default")
    items.sort(key=lambda x: x[0])
    if duration_s is not None and items:
        items = [it for it in items if (it[0] - items[0][0]) * 1e-9 <= duration_s]
    types = {s: log.types[getattr(tin, s)] for s in bus.writers if s != "plan"}
    # every message as a DDS sample up front: publishing then only restamps and writes
    samples = [(t, s, make_message(types[s], message_dict(types[s], m))) for t, s, m in items]
    deadline = time.monotonic() + wait_s
    need = [k for k in wait_for if k in bus.writers]
    while any(bus.matched(k) == 0 for k in need) and time.monotonic() < deadline:
        time.sleep(0.02)
    if say:
        say(
            f"publishing {log_path} on domain {bus.domain_id}: "
            + ", ".join(f"{getattr(tout, s)} ({bus.matched(s)} reader(s))" for s in bus.writers)
        )
    t0_ns = items[0][0]
    res = PublishResult(t_log0=t0_ns * 1e-9, rate=rate)
    res.t_wall0 = time.time() + 0.2
    dt_ns = round(res.t_wall0 * 1e9) - t0_ns
    black = {
        ("image" if k == "camera" else k): (res.t_log0 + a, res.t_log0 + b)
        for k, (a, b) in (blackout or {}).items()
    }
    plan = None
    if tout.plan:
        plan = make_message(
            "nav_msgs/msg/Path", _shift(reference_path(st.odom), dt_ns, rate, t0_ns)
        )
    next_plan = 0.0
    try:
        for t_ns, s, m in samples:
            t_log = t_ns * 1e-9
            if s in black and black[s][0] <= t_log < black[s][1]:
                continue
            due = res.wall(t_log)
            while True:
                now = time.time()
                if plan is not None and now >= next_plan:
                    bus.writers["plan"].write(plan)
                    next_plan = now + 1.0
                if now >= due:
                    break
                time.sleep(min(due - now, 0.005))
            _restamp(m, dt_ns, rate, t0_ns)
            bus.writers[s].write(m)
            res.counts[s] = res.counts.get(s, 0) + 1
    finally:
        if own:
            bus.close()
    return res


def _restamp(m, dt_ns: int, scale: float, t0_ns: int) -> None:
    """Move a sample's header stamps (its own, its transforms', its poses') to the wall clock."""
    for part in (m, *getattr(m, "transforms", ()), *getattr(m, "poses", ())):
        h = getattr(part, "header", None)
        if h is None:
            continue
        ns = int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)
        if ns > 0:
            ns = t0_ns + dt_ns + round((ns - t0_ns) / scale)
        h.stamp.sec, h.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
