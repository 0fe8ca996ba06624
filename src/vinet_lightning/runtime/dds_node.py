"""The runtime as a ROS 2 node on Cyclone DDS, no ROS installation needed.

``python -m vinet_lightning.runtime.dds_node --bundle B [--topics MAP] [--domain N]``

Subscribes to the topic map's camera, camera info, /tf_static, IMU, odometry, PWM and plan topics
and publishes /cmd_pwm, /cmd_vel, /terrain/prediction, /controller/active, /runtime/plan and
/runtime/events, as a ROS 2 node with ``rmw_cyclonedds_cpp`` would (``runtime/dds_bus.py``: ROS 2
names, CDR, ROS 2's default QoS). One thread: a wait set over the readers wakes the node when
data arrives, every sample goes to the node core (``runtime/node_core.py``: the same loop as
replay and sim, the same safe stop while inputs are missing or stale) and a step runs at the
bundle's control rate. Publishers joining and leaving are events (``publisher_joined``,
``publisher_left``); a topic published with another type than the map's never matches in DDS
and shows as a topic without publishers in the ``waiting`` note.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Callable
from typing import Any

from vinet_lightning.runtime.dds_bus import DdsBus
from vinet_lightning.runtime.dds_types import make_message
from vinet_lightning.runtime.node_core import OUTPUTS, NodeCore

__all__ = ["DdsNode", "main"]

_PROFILE = {"image": "sensor_in", "camera_info": "sensor_in", "imu": "sensor_in",
            "odom": "sensor_in", "tf_static": "static", "pwm": "default", "plan": "default"}  # fmt: skip
_KEEP = 100_000  # latency samples kept
_FIRST = {"cmd_pwm": 0, "cmd_vel": 1}  # write order of a tick's messages


class DdsNode:
    """The node core on a DDS bus: :meth:`spin` until ``stop()`` returns true or ``duration``."""

    def __init__(
        self, core: NodeCore, bus: DdsBus, on_step: Callable[[Any, list], None] | None = None
    ) -> None:
        """``on_step(out, msgs)``: called after each tick's messages are published (live view)."""
        self.core, self.bus, self.on_step = core, bus, on_step
        for s, (topic, typ) in core.inputs().items():
            bus.reader(s, topic, typ, _PROFILE[s])
        for k, (topic, typ) in OUTPUTS.items():
            bus.writer(k, topic, typ, "default")
        self.period = 1.0 / core.rb.control_hz
        self.wire_s: list[float] = []  # source timestamp → taken, per sample
        self.decode_s: list[float] = []  # take + CDR decode, per sample (a wake's mean)
        self.take_s: list[float] = []  # take + decode + node core, per wake
        self.pwm_s: list[float] = []  # the step's result → /cmd_pwm written, per tick
        self.publish_s: list[float] = []  # all of a tick's messages → DDS writes, per tick
        self.ticks = 0
        self._matched = {s: 0 for s in bus.readers}

    def poll(self) -> int:
        """Take every waiting sample into the core; the number taken."""
        n, core, now_ns = 0, self.core, time.time_ns()
        t0 = time.perf_counter()
        for s in self.bus.readers:
            t1 = time.perf_counter()
            try:
                samples = self.bus.take(s)
            except Exception as exc:  # undeserializable data: counted, the node goes on
                core.events.add(
                    now_ns * 1e-9, "bad_message", f"{core.types[s][0]}: cannot deserialize: {exc}"
                )
                continue
            if samples and len(self.decode_s) < _KEEP:
                self.decode_s.append((time.perf_counter() - t1) / len(samples))
            for m in samples:
                info = getattr(m, "sample_info", None)
                if info is not None and len(self.wire_s) < _KEEP:
                    self.wire_s.append((now_ns - int(info.source_timestamp)) * 1e-9)
                core.on_message(s, m, time.time())
                n += 1
        if n and len(self.take_s) < _KEEP:
            self.take_s.append(time.perf_counter() - t0)
        return n

    def _check_publishers(self, now: float) -> None:
        for s, was in self._matched.items():
            cur = self.bus.matched(s)
            if cur != was:
                topic = self.core.types[s][0]
                kind = "publisher_joined" if cur > was else "publisher_left"
                self.core.events.add(now, kind, f"{topic}: {cur} publisher(s)")
                self._matched[s] = cur

    def tick(self) -> None:
        """One control step and its messages on the wire."""
        now = time.time()
        out, msgs = self.core.tick(now)
        t0 = time.perf_counter()
        w = self.bus.writers
        # the commands first: nothing else delays the PWM on the wire
        for key, d in sorted(msgs, key=lambda kd: _FIRST.get(kd[0], 2)):
            w[key].write(make_message(OUTPUTS[key][1], d))
            if key == "cmd_pwm" and len(self.pwm_s) < _KEEP:
                self.pwm_s.append(time.perf_counter() - t0)
        if len(self.publish_s) < _KEEP:
            self.publish_s.append(time.perf_counter() - t0)
        self.ticks += 1
        if self.on_step is not None:
            self.on_step(out, msgs)

    def spin(self, duration: float | None = None, stop: Callable[[], bool] | None = None) -> None:
        """Wake on data, tick at the control rate, until ``duration`` s or ``stop()``."""
        t_end = None if duration is None else time.monotonic() + duration
        nxt = time.monotonic()
        next_check = 0.0
        while (t_end is None or time.monotonic() < t_end) and not (stop and stop()):
            self.bus.wait(max(0.0, min(nxt - time.monotonic(), 0.1)))
            self.poll()
            mono = time.monotonic()
            if mono >= nxt:
                self.tick()
                nxt += self.period
                if nxt < mono:  # a long stall: skip the missed periods, do not burst
                    self.core.events.count("ticks_missed", int((mono - nxt) / self.period) + 1)
                    nxt = mono + self.period
            if mono >= next_check:
                self._check_publishers(time.time())
                next_check = mono + 0.5


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.runtime.dds_node",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example, next to a ROS 2 system on this machine (ROS_DOMAIN_ID=0,\n"
        "RMW_IMPLEMENTATION=rmw_cyclonedds_cpp):\n"
        "  python -m vinet_lightning.runtime.dds_node --bundle dist/vinet-v1 --live 8765\n",
    )
    ap.add_argument("--bundle", required=True, help="robot bundle folder or .tar.gz (deploy's)")
    ap.add_argument(
        "--topics", help="topic map (conf/data/topics/<name>.yaml or a path); default: the bundle's"
    )
    ap.add_argument(
        "--domain",
        type=int,
        default=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),
        help="DDS domain = ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID or 0)",
    )
    ap.add_argument(
        "--interface",
        default="lo",
        help="network interface to bind (default lo: "
        "this machine only); ignored when CYCLONEDDS_URI is set",
    )
    ap.add_argument(
        "--peer",
        action="append",
        default=[],
        metavar="ADDR",
        help="unicast discovery peer (repeatable; default 127.0.0.1)",
    )
    ap.add_argument(
        "--image-type",
        choices=["sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image"],
        help="the camera topic's type (default: by its name, …/compressed)",
    )
    ap.add_argument("--settings", help="runtime settings YAML (default conf/runtime/default.yaml)")
    ap.add_argument("--duration", type=float, help="stop after this many seconds (default: Ctrl-C)")
    ap.add_argument(
        "--live",
        nargs="?",
        const=8765,
        type=int,
        metavar="PORT",
        help="serve the live Foxglove view on 127.0.0.1:PORT (default 8765)",
    )
    ap.add_argument("--json", metavar="FILE", help="at exit: counts, latency and DDS timings")
    ap.add_argument("--quiet", action="store_true", help="no event lines")
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    from vinet_lightning.cli import user_errors_exit

    @user_errors_exit
    def run() -> int:
        from vinet_lightning.errors import UserError
        from vinet_lightning.logs.topics import load_topic_map
        from vinet_lightning.runtime.robot_bundle import open_bundle
        from vinet_lightning.runtime.settings import load_runtime_settings

        args = _parser().parse_args(argv)
        if not 0 <= args.domain <= 232:  # before the (slow) bundle
            raise UserError(f"--domain {args.domain}: a ROS 2 domain id is 0..232 (ROS_DOMAIN_ID)")
        rt = load_runtime_settings(args.settings)
        rb = open_bundle(args.bundle, compiled_nmpc=rt.nmpc_solver == "compiled")
        tmap = load_topic_map(args.topics) if args.topics else load_topic_map(rb.prep.topics)
        say = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
        core = NodeCore(rb, rt, tmap, args.image_type, log=say)
        live = None
        if args.live is not None:
            from vinet_lightning.runtime.live import LiveView

            live = LiveView(rb, port=args.live, say=print)
        bus = DdsBus(args.domain, args.interface, tuple(args.peer) or ("127.0.0.1",))
        node = DdsNode(core, bus, on_step=live.node_step(core) if live else None)
        stopping = []
        signal.signal(signal.SIGTERM, lambda *a: stopping.append(1))
        print(
            f"dds node on domain {args.domain} ({'CYCLONEDDS_URI' if bus.config is None else args.interface}): "
            + ", ".join(f"{t} [{ty}]" for t, ty in core.inputs().values())
            + " -> "
            + ", ".join(t for t, _ in OUTPUTS.values()),
            flush=True,
        )
        try:
            node.spin(args.duration, stop=lambda: bool(stopping))
        except KeyboardInterrupt:
            pass
        finally:
            if live is not None:
                live.close()
        _summary(node, args.json)
        bus.close()
        return 0

    return run()


def _summary(node: DdsNode, path: str | None) -> None:
    import numpy as np

    core = node.core
    counts = dict(core.events.counts)
    lat = core.loop.latency.summary() if core.loop is not None else {}

    def pct(x: list[float]) -> dict:
        a = np.asarray(x, float)
        if not len(a):
            return {"n": 0}
        return {
            "n": len(a),
            "p50_ms": float(np.percentile(a, 50) * 1e3),
            "p99_ms": float(np.percentile(a, 99) * 1e3),
            "max_ms": float(a.max() * 1e3),
        }

    dds = {
        "wire": pct(node.wire_s),
        "decode": pct(node.decode_s),
        "take": pct(node.take_s),
        "pwm": pct(node.pwm_s),
        "publish": pct(node.publish_s),
    }
    print(
        f"\n{node.ticks} ticks; events: "
        + (", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none"),
        flush=True,
    )
    for k, v in dds.items():
        if v["n"]:
            print(f"dds {k:<8} n {v['n']:>6}  p50 {v['p50_ms']:.3f} ms  p99 {v['p99_ms']:.3f} ms")
    if core.loop is not None:
        print(core.loop.latency.table())
    if path:
        from vinet_lightning.atomic import atomic_write_json

        atomic_write_json(path, {"ticks": node.ticks, "counts": counts, "latency": lat, "dds": dds})


if __name__ == "__main__":
    sys.exit(main())
