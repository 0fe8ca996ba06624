"""Does the DDS node keep its rate, and what does it add to the in-process loop? (loopback)

Headline (``headline``): over >= 60 s of a replay at real rate (``--duration``; the log is
published again until then), the node's missed ticks, step overruns and its own added latency per
command, newest input's DDS source stamp → ``/cmd_pwm`` written (``dds.added``, p50/p99); taken
only at a 1-minute load average <= 0.5 before the start (else ``headline: null`` and the reason).
Also: 1. the node (``runtime.dds_node``, its own process) under that replay, per sample its wire
time and take + CDR decode, per tick the step's result → /cmd_pwm and → all messages written,
against the same log replayed in-process; 2. the transport alone: an IMU-sized sample written
and taken between two participants of this process, the node core's IMU ingest against the
loop's own, the tick's output messages built and written. Per stage the sums of p50s and of
p99s of wire + decode + ingest + PWM write (``added_p99_bound_ms``: a bound, not a measurement).

    python bench/bench_dds_node.py --bundle dist/vinet-v1 --log logs/run.mcap [--duration 60]

Prints the figures and writes bench/results/dds_node.json (with provenance).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import _common as bc

PCT = ("n", "p50", "p99", "max")


def _node_run(args, tmp: Path) -> dict:
    from vinet_lightning.runtime.dds_replay import publish_log

    summary = tmp / "node.json"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("CYCLONEDDS_URI", None)
    cmd = [sys.executable, "-m", "vinet_lightning.runtime.dds_node", "--bundle", args.bundle]
    cmd += ["--domain", str(args.domain), "--json", str(summary), "--quiet", "--activate"]
    cmd += ["--topics", args.topics] if args.topics else []
    node = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    counts: dict[str, int] = {}
    t_end = time.monotonic() + args.duration
    try:
        while time.monotonic() < t_end:  # the log again until the run is long enough
            left = t_end - time.monotonic()
            res = publish_log(args.log, args.log_topics, args.topics, domain_id=args.domain,
                              say=print, wait_s=180, duration_s=left)  # fmt: skip
            for k, v in res.counts.items():
                counts[k] = counts.get(k, 0) + v
        time.sleep(1.0)
    finally:
        node.terminate()
        out, _ = node.communicate(timeout=120)
    if node.returncode != 0:
        raise SystemExit(f"node failed:\n{out}")
    return {**json.loads(summary.read_text()), "published": counts}


def quiet_reason(load1: float, duration: float) -> str | None:
    """Why no headline may be taken (None: it may): a busy machine or a short run."""
    if load1 > 0.5:
        return f"1-minute load average {load1:.2f} > 0.5 before the start: not a quiet machine"
    if duration < 60:
        return f"a run of {duration:g} s < 60 s"
    return None


def headline(node: dict) -> dict:
    """The node's own figures: missed ticks, overruns, added latency (source stamp → write)."""
    c, added = node["counts"], node["dds"]["added"]
    out = {"ticks": node["ticks"], **{k: c.get(k, 0) for k in ("ticks_missed", "step_overrun")}}
    return {**out, **{f"added_{k}": added.get(k) for k in ("p50_ms", "p99_ms", "n")}}


def _transport(n: int) -> dict:
    """Wire time of IMU samples between two participants of this process; ingest and output."""
    from vinet_lightning.runtime.dds_bus import DdsBus
    from vinet_lightning.runtime.dds_types import make_message

    dom = 200 + os.getpid() % 30
    a, b = DdsBus(dom), DdsBus(dom)
    w = a.writer("imu", "/bench/imu", "sensor_msgs/msg/Imu", "sensor")
    b.reader("imu", "/bench/imu", "sensor_msgs/msg/Imu", "sensor_in")
    t_end = time.monotonic() + 10
    while b.matched("imu") == 0 and time.monotonic() < t_end:
        time.sleep(0.01)
    imu = {"header": {"frame_id": "imu_link"}, "linear_acceleration": {"z": 9.81}}
    msg = make_message("sensor_msgs/msg/Imu", imu)
    wire = []
    for _ in range(n):
        t0 = time.perf_counter()
        w.write(msg)
        got = []
        while not got:
            b.wait(0.1)
            got = b.take("imu")
        wire.append(time.perf_counter() - t0)
        time.sleep(0.002)
    a.close()
    b.close()
    return {"write_to_take": bc.ms(wire, PCT)}


def _core_costs(rb, settings, tmap, n: int) -> dict:
    """The node core's IMU ingest vs the loop's own, and the output messages' build + write."""
    from vinet_lightning.runtime import messages as M
    from vinet_lightning.runtime.dds_bus import DdsBus
    from vinet_lightning.runtime.dds_types import make_message
    from vinet_lightning.runtime.loop import RuntimeLoop
    from vinet_lightning.runtime.node_core import OUTPUTS, NodeCore

    core = NodeCore(rb, settings, tmap, log=lambda s: None)
    core.loop = RuntimeLoop(rb, settings, np.eye(3), perception=core._perception)
    loop = RuntimeLoop(rb, settings, np.eye(3), perception=core._perception)
    imu_t = make_message("sensor_msgs/msg/Imu", {"header": {"frame_id": "imu_link"}})
    core_s, loop_s = [], []
    for k in range(n):
        t = 1.0 + k * 0.005
        imu_t.header.stamp.sec, imu_t.header.stamp.nanosec = int(t), round((t % 1) * 1e9)
        imu_t.linear_acceleration.z = 9.81 + 0.01 * np.sin(k)
        core_s.append(bc.timed(core.on_message, "imu", imu_t, t)[1])
        # the loop's own ingest, the message's conversion included (as the core does it)
        t0 = time.perf_counter()
        loop.on_imu(np.array([t + 1e-4]), M.imu_sample(imu_t)[None])
        loop_s.append(time.perf_counter() - t0)
    bus = DdsBus(230 + os.getpid() % 2)
    for key, (topic, typ) in OUTPUTS.items():
        bus.writer(key, topic, typ)
    plan = np.zeros((20, 3))
    out_s, pwm_s = [], []
    for k in range(n // 10):
        t0 = time.perf_counter()
        msgs = [
            ("cmd_pwm", M.track_pwm_message(k, (0.1, 0.2))),
            ("cmd_vel", M.twist_message((0.3, 0.0))),
            ("active", {"data": "grass"}),
            ("plan", M.path_message(k, plan, "odom")),
        ]
        for key, d in msgs:
            bus.writers[key].write(make_message(OUTPUTS[key][1], d))
            if key == "cmd_pwm":
                pwm_s.append(time.perf_counter() - t0)
        out_s.append(time.perf_counter() - t0)
    bus.close()
    added = np.asarray(core_s) - np.asarray(loop_s)
    runs = {"core_on_imu": core_s, "loop_on_imu": loop_s, "ingest_added": added,
            "pwm_build_write": pwm_s, "output_build_write": out_s}  # fmt: skip
    return {k: bc.ms(v, PCT) for k, v in runs.items()}


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/dds_node.json")
    ap.add_argument("--bundle", required=True, help="robot bundle folder")
    ap.add_argument("--log", required=True, help="a recorded log (.mcap) of the bundle's robot")
    ap.add_argument("--topics", help="the node's topic map (default: the bundle's)")
    ap.add_argument("--log-topics", default="default", help="the log's topic map")
    ap.add_argument("--duration", type=float, default=60.0, help="s of publishing (>= 60 for a headline)")  # fmt: skip
    ap.add_argument("--domain", type=int, default=150, help="DDS domain of the run")
    ap.add_argument("--samples", type=int, default=2000, help="transport/ingest samples")
    ap.add_argument("--seed", type=int, default=0, help="(recorded; nothing is random here)")
    args = ap.parse_args()

    from vinet_lightning.logs.topics import load_topic_map
    from vinet_lightning.runtime.replay import replay
    from vinet_lightning.runtime.robot_bundle import open_bundle
    from vinet_lightning.runtime.settings import load_runtime_settings

    load1 = os.getloadavg()[0]  # before anything of ours runs
    why_not = quiet_reason(load1, args.duration)
    print(f"1-minute load average before the start: {load1:.2f}" + f" ({why_not})" * bool(why_not))
    rb = open_bundle(args.bundle)
    settings = load_runtime_settings()
    tmap = load_topic_map(args.topics or rb.prep.topics)
    base = replay(rb, args.log, settings, say=None, keep_steps=False).loop.latency.summary()
    bc.show(f"in-process loop step (replay of {args.log})", base["step"])
    with tempfile.TemporaryDirectory() as tmp:
        node = _node_run(args, Path(tmp))
    d, h = node["dds"], headline(node)
    bc.show("node (added: newest input's source stamp → /cmd_pwm write)", h)
    if why_not:
        print(f"  [no headline: {why_not}]")
    for k in ("wire", "decode", "take", "pwm", "publish"):
        bc.show(f"node {k}", d[k])
    bc.show("node loop step", node["latency"]["step"])
    tr = _transport(args.samples)
    costs = _core_costs(rb, settings, tmap, args.samples)
    for k, v in {**tr, **costs}.items():
        bc.show(k, v)
    sums = {}  # input → PWM on the wire, per stage: sums of p50s and of p99s
    for q in ("p50_ms", "p99_ms"):
        ingest = costs["ingest_added"][q]
        sums[q] = {
            "transport_alone": tr["write_to_take"][q] + ingest + costs["pwm_build_write"][q],
            "node_under_replay": d["wire"][q] + d["decode"][q] + ingest + d["pwm"][q],
        }
    bc.show("added latency, input → PWM (sums of p50s, aim of p99s <= 2 ms)", sums["p50_ms"])
    bc.show("added latency, input → PWM (sums of p99s)", sums["p99_ms"])
    result = {
        "headline": None if why_not else h,
        "headline_reason": why_not,
        "load_average_1min_before": load1,
        "duration_s": args.duration,
        "in_process": base,
        "node": node,
        "transport": tr,
        "core": costs,
        "added_p50_ms": sums["p50_ms"],
        "added_p99_bound_ms": sums["p99_ms"],
    }
    bc.write(args.out, result, args=args, seed=args.seed, data=[args.log, args.bundle])
    return 0


if __name__ == "__main__":
    sys.exit(main())
