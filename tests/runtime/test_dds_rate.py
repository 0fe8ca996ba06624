"""The node keeps its rate: perception in its own thread, so a perception that takes 200 ms a
frame (a stub of the model; the node, the loop, DDS and the inputs are the real ones: the
session's log published on loopback by another process) misses no control tick, and the steps
that take a prediction in do not wait for it. On an oversubscribed machine (load average above
the core count) the NMPC itself overruns, so there the test asserts only what perception could
have caused: fewer missed ticks than a blocking 200 ms perception would skip."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np

from vinet_lightning.perception import Prediction

SLEEP_S = 0.2
RATE = 2.0  # the 20 s log in 10 s


class SlowPerception:
    """The bundle's class order, a fixed answer, 200 ms a frame."""

    def __init__(self, class_names):
        self.n, self.names, self.calls = len(class_names), class_names, 0

    def __call__(self, t, patch, window):
        time.sleep(SLEEP_S)
        self.calls += 1
        p = np.full(self.n, 1.0 / self.n, np.float32)
        p[0] += 0.1
        p /= p.sum()
        return Prediction(t, p, self.names[0], float(p[0]))


def test_a_200_ms_perception_misses_no_tick(robot_bundle, settings, log, tmp_path):
    from vinet_lightning.logs.topics import load_topic_map
    from vinet_lightning.runtime.dds_bus import DdsBus
    from vinet_lightning.runtime.dds_node import DdsNode
    from vinet_lightning.runtime.node_core import NodeCore

    os.environ.pop("CYCLONEDDS_URI", None)
    domain = 10 + os.getpid() % 90
    slow = SlowPerception(robot_bundle.class_names)
    bus = DdsBus(domain)
    tmap = load_topic_map("default")  # the node feeds back its own /cmd_pwm
    node = DdsNode(
        bus, lambda: NodeCore(robot_bundle, settings, tmap, perception=slow, threaded=True)
    )
    assert node.change_state("configure") and node.change_state("activate")
    # the robot's sensors: the log published at twice real time by a process of its own
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONWARNINGS="ignore")
    pub = subprocess.Popen(
        [sys.executable, "-m", "vinet_lightning.runtime", "--bundle", str(tmp_path / "unused"),
         "--replay", str(log), "--publish", "--topics", "default", "--domain", str(domain),
         "--rate", str(RATE)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )  # fmt: skip
    t0, load_before = time.monotonic(), os.getloadavg()[0]
    try:
        node.spin(duration=120, stop=lambda: pub.poll() is not None)
    finally:
        out = pub.communicate(timeout=60)[0]
        node.close()
        bus.close()
    assert pub.returncode == 0, out
    counts = node.core.events.counts
    assert slow.calls >= 5, (slow.calls, dict(counts))  # frames reached the slow model
    assert counts["predictions"] >= 5
    missed = counts.get("ticks_missed", 0)
    if load_before <= (os.cpu_count() or 1):
        assert missed == 0, dict(counts)
    else:  # an oversubscribed machine stalls the NMPC too (nmpc_over_budget): then at least
        # no frame held a tick back; a 200 ms step per frame would skip >= 3 periods each
        assert missed < 3 * slow.calls, (load_before, dict(counts))
    # ticks went on at the control rate all along
    assert node.ticks + missed >= 0.9 * (time.monotonic() - t0) / node.period
    lat = node.core.loop.latency.summary()
    # the steps that took a prediction in did not contain its 200 ms
    assert lat["step_frame"]["n"] >= 5 and lat["step_frame"]["p50_ms"] < SLEEP_S * 1e3, lat
    assert len(node.added_s) > 50
