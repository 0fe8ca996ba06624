"""The runtime as a ROS 2 managed node (``vinet_terrain``) on Cyclone DDS, no ROS installation
needed.

``python -m vinet_lightning.runtime.dds_node --bundle B [--params FILE] [--activate]``

A managed node (``runtime/lifecycle.py``): it starts unconfigured; ``configure`` opens and
verifies the bundle and subscribes to the topic map's camera, camera info, /tf_static, IMU,
odometry, PWM and plan topics; ``activate`` starts commanding; ``deactivate`` sends one zero
command and stops commanding; ``shutdown`` ends it. The transitions come from
``/vinet_terrain/change_state`` (``lifecycle_msgs/srv/ChangeState``, ``ros2 lifecycle set``) or
``--activate``; ``/vinet_terrain/get_state`` answers the state, and each state change is a
``lifecycle_msgs/TransitionEvent`` on ``/vinet_terrain/transition_event``. It publishes /cmd_pwm
and /cmd_vel (only while active), ``vision_msgs/Classification`` on /terrain/classification with
a latched ``vision_msgs/LabelInfo`` on /terrain/label_info, /controller/active, /runtime/plan,
/runtime/events and ``diagnostic_msgs/DiagnosticArray`` on /diagnostics at 1 Hz
(``runtime/diagnostics.py``), as a ROS 2 node with ``rmw_cyclonedds_cpp`` would
(``runtime/dds_bus.py``: ROS 2 names, CDR, ROS 2's default QoS, services as rmw_cyclonedds maps
them).

A wait set over the readers wakes the node when data or a request arrives; every sample goes to
the node core (``runtime/node_core.py``: the same loop as replay and sim, the same safe stop
while inputs are missing or stale) and a step runs at the bundle's control rate. Perception runs
in a thread of its own (``runtime/perception_worker.py``): a tick takes the newest finished
prediction and never waits for a frame. The added latency of each command is measured from the
newest input's source timestamp to the command's write. Publishers joining and leaving are
events (``publisher_joined``, ``publisher_left``); a topic published with another type than the
map's never matches in DDS and shows as a topic without publishers in the ``waiting`` note.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Callable
from typing import Any

from vinet_lightning.runtime import messages as M
from vinet_lightning.runtime.dds_bus import DdsBus
from vinet_lightning.runtime.dds_types import make_message
from vinet_lightning.runtime.diagnostics import Diagnostics
from vinet_lightning.runtime.lifecycle import Lifecycle, TransitionError
from vinet_lightning.runtime.node_core import COMMANDS, LATCHED, OUTPUTS, NodeCore
from vinet_lightning.runtime.node_params import NODE_NAME, NodeParams, load_params, params_yaml

__all__ = ["DdsNode", "main"]

_PROFILE = {"image": "sensor_in", "camera_info": "sensor_in", "imu": "sensor_in",
            "odom": "sensor_in", "tf_static": "static", "pwm": "default", "plan": "default"}  # fmt: skip
_KEEP = 100_000  # latency samples kept
_FIRST = {"cmd_pwm": 0, "cmd_vel": 1}  # write order of a tick's messages
_IDLE_PERIOD = 0.05  # s between service polls before the bundle's rate is known
_DIAG_PERIOD = 1.0  # s between /diagnostics reports


class DdsNode:
    """A managed node on a DDS bus: ``configure()`` makes its :class:`NodeCore`; :meth:`spin`
    until ``stop()`` returns true, ``duration`` or shutdown."""

    def __init__(
        self,
        bus: DdsBus,
        configure: Callable[[], NodeCore],
        on_step: Callable[[Any, list], None] | None = None,
        name: str = NODE_NAME,
        say: Callable[[str], None] | None = None,
    ) -> None:
        """``configure()``: opens the bundle and returns the node core (the ``configure``
        transition); ``on_step(out, msgs)``: after each tick's messages (the live view)."""
        self.bus, self._make_core, self.on_step, self.name = bus, configure, on_step, name
        self.say = say or (lambda s: None)
        self.core: NodeCore | None = None
        self.retired: NodeCore | None = None
        self.lifecycle = Lifecycle(
            {
                "configure": self._on_configure,
                "cleanup": self._on_cleanup,
                "activate": lambda: True,
                "deactivate": self._zero_command,
                "shutdown": self._on_shutdown,
            },
            on_event=self._transition_event,
        )
        self.diagnostics = Diagnostics(name)
        for k, (topic, typ) in OUTPUTS.items():
            bus.writer(k, topic, typ, "static" if k in LATCHED else "default")
        bus.writer(
            "transition_event", f"/{name}/transition_event", "lifecycle_msgs/msg/TransitionEvent"
        )
        bus.server("change_state", f"/{name}/change_state", "lifecycle_msgs/srv/ChangeState")
        bus.server("get_state", f"/{name}/get_state", "lifecycle_msgs/srv/GetState")
        self.period = _IDLE_PERIOD
        self.wire_s: list[float] = []  # source timestamp → taken, per sample
        self.decode_s: list[float] = []  # take + CDR decode, per sample (a wake's mean)
        self.take_s: list[float] = []  # take + decode + node core, per wake
        self.pwm_s: list[float] = []  # the step's result → /cmd_pwm written, per tick
        self.publish_s: list[float] = []  # all of a tick's messages → DDS writes, per tick
        self.added_s: list[float] = []  # newest input's source stamp → /cmd_pwm written
        self.ticks = 0
        self.commands = 0  # command messages written (/cmd_pwm and /cmd_vel)
        self.zero_commands = 0  # zero commands sent on deactivate and shutdown
        self._newest_src_ns = 0  # the newest source timestamp of any input taken
        self._matched: dict[str, int] = {}

    # -- lifecycle -------------------------------------------------------------------------
    @property
    def state(self) -> str:
        """The lifecycle state: unconfigured, inactive, active, finalized."""
        return self.lifecycle.state

    def change_state(self, transition: int | str) -> bool:
        """One lifecycle transition (TransitionError when not allowed from the state)."""
        ok = self.lifecycle.change(transition)
        if not ok:
            self._event("transition_failed", self.lifecycle.last_error or "")
        return ok

    def _on_configure(self) -> bool:
        core = self._make_core()
        self.core = core
        for s, (topic, typ) in core.inputs().items():
            if s not in self.bus.readers:
                self.bus.reader(s, topic, typ, _PROFILE[s])
        self._matched = {s: 0 for s in core.inputs()}
        core.events.sinks.append(self.diagnostics.on_event)
        self.period = 1.0 / core.rb.control_hz
        self.bus.writers["label_info"].write(
            make_message(OUTPUTS["label_info"][1], core.label_info(time.time()))
        )
        return True

    def _on_cleanup(self) -> bool:
        if self.core is not None:
            self.core.close()
            self.retired = self.core  # its counts stay for the summary
        self.core = None
        self.period = _IDLE_PERIOD
        return True

    def _on_shutdown(self) -> bool:
        if self.state == "active":
            self._zero_command()
        return self._on_cleanup()

    def _zero_command(self) -> bool:
        """One zero command (PWM and twist): what deactivating leaves the robot with."""
        now, w = time.time(), self.bus.writers
        w["cmd_pwm"].write(make_message(OUTPUTS["cmd_pwm"][1], M.track_pwm_message(now, (0, 0))))
        w["cmd_vel"].write(make_message(OUTPUTS["cmd_vel"][1], M.twist_message((0.0, 0.0))))
        self.commands += 2
        self.zero_commands += 1
        return True

    def _transition_event(self, ev: dict) -> None:
        self.bus.writers["transition_event"].write(
            make_message("lifecycle_msgs/msg/TransitionEvent", ev)
        )
        if ev["goal_state"]["id"] < 10:  # a primary state reached
            self._event("lifecycle", f"{ev['start_state']['label']} -> {ev['goal_state']['label']}")

    def _event(self, kind: str, detail: str) -> None:
        if self.core is not None:
            self.core.events.add(time.time(), kind, detail)  # logged and on /runtime/events
            return
        self.say(f"{kind} {detail}".rstrip())
        self.bus.writers["events"].write(
            make_message(OUTPUTS["events"][1], M.event_message(time.time(), kind, detail))
        )

    def serve(self) -> None:
        """Answer the waiting change_state and get_state requests (rmw_cyclonedds' request
        header copied into each reply)."""
        for req in self.bus.take("change_state"):
            tr = req.transition
            try:
                ok = self.change_state(int(tr.id) or str(tr.label))
            except TransitionError as exc:
                self._event("transition_refused", str(exc))
                ok = False
            reply = {"guid": req.guid, "seq": req.seq, "success": ok}
            self.bus.servers["change_state"][1].write(
                make_message("lifecycle_msgs/srv/ChangeState_Response", reply)
            )
        for req in self.bus.take("get_state"):
            reply = {
                "guid": req.guid,
                "seq": req.seq,
                "current_state": self.lifecycle.state_message(),
            }
            self.bus.servers["get_state"][1].write(
                make_message("lifecycle_msgs/srv/GetState_Response", reply)
            )

    # -- data ------------------------------------------------------------------------------
    def poll(self) -> int:
        """Take every waiting sample into the core; the number taken."""
        core = self.core
        if core is None:
            return 0
        n, now_ns = 0, time.time_ns()
        t0 = time.perf_counter()
        for s in core.types:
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
                if info is not None:
                    src = int(info.source_timestamp)
                    self._newest_src_ns = max(self._newest_src_ns, src)
                    if len(self.wire_s) < _KEEP:
                        self.wire_s.append((now_ns - src) * 1e-9)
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
        """One control step and its messages on the wire (commands only while active)."""
        if self.core is None:
            return
        now = time.time()
        out, msgs = self.core.tick(now, commanding=self.state == "active")
        t0 = time.perf_counter()
        w = self.bus.writers
        # the commands first: nothing else delays the PWM on the wire
        for key, d in sorted(msgs, key=lambda kd: _FIRST.get(kd[0], 2)):
            w[key].write(make_message(OUTPUTS[key][1], d))
            if key in COMMANDS:
                self.commands += 1
            if key == "cmd_pwm":
                if len(self.pwm_s) < _KEEP:
                    self.pwm_s.append(time.perf_counter() - t0)
                if self._newest_src_ns and len(self.added_s) < _KEEP:
                    self.added_s.append((time.time_ns() - self._newest_src_ns) * 1e-9)
        if len(self.publish_s) < _KEEP:
            self.publish_s.append(time.perf_counter() - t0)
        self.ticks += 1
        if self.on_step is not None:
            self.on_step(out, msgs)

    def publish_diagnostics(self) -> None:
        """One DiagnosticArray on /diagnostics."""
        d = self.diagnostics.report(time.time(), self.core, self.state)
        self.bus.writers["diagnostics"].write(make_message(OUTPUTS["diagnostics"][1], d))

    def spin(self, duration: float | None = None, stop: Callable[[], bool] | None = None) -> None:
        """Wake on data or requests, tick at the control rate, /diagnostics at 1 Hz, until
        ``duration`` s, ``stop()`` or the shutdown transition."""
        t_end = None if duration is None else time.monotonic() + duration
        nxt = next_diag = time.monotonic()
        next_check = 0.0
        while (t_end is None or time.monotonic() < t_end) and not (stop and stop()):
            self.bus.wait(max(0.0, min(nxt - time.monotonic(), 0.1)))
            self.serve()
            if self.state == "finalized":
                break
            self.poll()
            mono = time.monotonic()
            if mono >= nxt:
                self.tick()
                nxt += self.period
                if nxt < mono:  # a long stall: skip the missed periods, do not burst
                    if self.core is not None:
                        n = int((mono - nxt) / self.period) + 1
                        self.core.events.count("ticks_missed", n)
                    nxt = mono + self.period
            if mono >= next_diag:
                self.publish_diagnostics()
                next_diag += _DIAG_PERIOD
                if next_diag < mono:
                    next_diag = mono + _DIAG_PERIOD
            if mono >= next_check and self.core is not None:
                self._check_publishers(time.time())
                next_check = mono + 0.5

    def close(self) -> None:
        """Stop commanding (one zero command when active), stop the perception thread."""
        if self.state == "active":
            self._zero_command()
        if self.core is not None:
            self.core.close()


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.runtime.dds_node",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example, next to a ROS 2 system on this machine (ROS_DOMAIN_ID=0,\n"
        "RMW_IMPLEMENTATION=rmw_cyclonedds_cpp):\n"
        "  python -m vinet_lightning.runtime.dds_node --bundle dist/vinet-v1 --activate --live 8765\n"
        "  python -m vinet_lightning.runtime.dds_node --print-params > vinet_terrain.yaml\n"
        "  python -m vinet_lightning.runtime.dds_node --params vinet_terrain.yaml\n"
        "  ros2 lifecycle set /vinet_terrain configure; ros2 lifecycle set /vinet_terrain activate\n"
        "(docs/ros2.md)\n",
    )
    ap.add_argument(
        "--bundle", help="robot bundle folder or .tar.gz (deploy's); default: the parameters'"
    )
    ap.add_argument(
        "--params",
        metavar="FILE",
        help="ROS 2 parameters YAML (/vinet_terrain: or /**:, then ros__parameters:): bundle, "
        "topics, image_type, runtime settings; the flags below override it",
    )
    ap.add_argument(
        "--print-params", action="store_true", help="write the default parameters file and exit"
    )
    ap.add_argument(
        "--activate",
        action="store_true",
        help="configure and activate at start (scripted bring-up); default: start unconfigured "
        "and wait for /vinet_terrain/change_state",
    )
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
        import dataclasses

        from vinet_lightning.errors import UserError
        from vinet_lightning.logs.topics import load_topic_map
        from vinet_lightning.runtime.robot_bundle import open_bundle
        from vinet_lightning.runtime.settings import load_runtime_settings

        args = _parser().parse_args(argv)
        if args.print_params:
            sys.stdout.write(params_yaml())
            return 0
        if not 0 <= args.domain <= 232:  # before the (slow) bundle
            raise UserError(f"--domain {args.domain}: a ROS 2 domain id is 0..232 (ROS_DOMAIN_ID)")
        params = load_params(args.params) if args.params else NodeParams()
        params = dataclasses.replace(
            params,
            bundle=args.bundle or params.bundle,
            topics=args.topics or params.topics,
            image_type=args.image_type or params.image_type,
            runtime=load_runtime_settings(args.settings) if args.settings else params.runtime,
        )
        if not params.bundle:
            raise UserError(
                "no bundle: give --bundle DIR, or `bundle:` in the --params file's ros__parameters"
            )
        say = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
        live: list = []

        def configure() -> NodeCore:
            rt = params.runtime
            rb = open_bundle(params.bundle, compiled_nmpc=rt.nmpc_solver == "compiled")
            tmap = load_topic_map(params.topics or rb.prep.topics)
            core = NodeCore(rb, rt, tmap, params.image_type or None, log=say, threaded=True)
            if args.live is not None and not live:
                from vinet_lightning.runtime.live import LiveView

                live.append(LiveView(rb, port=args.live, say=print))
                node.on_step = live[0].node_step(core)
            print(
                f"configured: {', '.join(f'{t} [{ty}]' for t, ty in core.inputs().values())}",
                flush=True,
            )
            return core

        bus = DdsBus(args.domain, args.interface, tuple(args.peer) or ("127.0.0.1",))
        node = DdsNode(bus, configure, name=NODE_NAME, say=say)
        stopping = []
        signal.signal(signal.SIGTERM, lambda *a: stopping.append(1))
        where = "CYCLONEDDS_URI" if bus.config is None else args.interface
        print(
            f"dds node /{NODE_NAME} on domain {args.domain} ({where}): "
            + ", ".join(t for t, _ in OUTPUTS.values()),
            flush=True,
        )
        try:
            if args.activate:
                for tr in ("configure", "activate"):
                    if not node.change_state(tr):
                        raise UserError(f"lifecycle {tr}: {node.lifecycle.last_error}")
            node.spin(args.duration, stop=lambda: bool(stopping))
        except KeyboardInterrupt:
            pass
        finally:
            node.close()
            for lv in live:
                lv.close()
        _summary(node, args.json)
        bus.close()
        return 0

    return run()


def _summary(node: DdsNode, path: str | None) -> None:
    import numpy as np

    core = node.core or node.retired
    counts = dict(core.events.counts) if core is not None else {}
    loop = core.loop if core is not None else None
    lat = loop.latency.summary() if loop is not None else {}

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
        "added": pct(node.added_s),
    }
    print(
        f"\n{node.ticks} ticks; events: "
        + (", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none"),
        flush=True,
    )
    for k, v in dds.items():
        if v["n"]:
            print(f"dds {k:<8} n {v['n']:>6}  p50 {v['p50_ms']:.3f} ms  p99 {v['p99_ms']:.3f} ms")
    if loop is not None:
        print(loop.latency.table())
    if path:
        from vinet_lightning.atomic import atomic_write_json

        atomic_write_json(
            path,
            {
                "ticks": node.ticks,
                "commands": node.commands,
                "state": node.state,
                "counts": counts,
                "latency": lat,
                "dds": dds,
            },
        )


if __name__ == "__main__":
    sys.exit(main())
