"""ROS 2 on the wire, on the loopback interface: a replayer participant publishes a recorded log
at real rate, the DDS node (a separate process, ``--activate``) runs the bundle, and a third
participant checks /cmd_pwm, /terrain/classification and /runtime/events: the same predictions as
``runtime --replay`` of the same log, and a camera blackout mid-replay giving the safe stop (zero
PWM) on the wire; /diagnostics going WARN (camera stale) then ERROR (fallback); a late joiner
receiving the latched LabelInfo; every standard message recorded to an MCAP decoding in rosbags."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

from vinet_lightning.config import conf_path
from vinet_lightning.runtime.replay import replay
from vinet_lightning.runtime.settings import load_runtime_settings

DURATION = 9.0  # s of the log published
BLACKOUT = (3.5, 6.5)  # camera silent, s from the log's start
SETTINGS = {"sensor_timeout_s": 0.5, "fallback_after_s": 0.8, "stop_after_s": 1.5}


@pytest.fixture(scope="module")
def wire(robot_bundle, bundle, log, tmp_path_factory):
    """Run replayer → node → probe once; (probe samples, publish result, node summary, paths)."""
    from vinet_lightning.runtime.dds_bus import DdsBus
    from vinet_lightning.runtime.dds_replay import publish_log

    tmp = tmp_path_factory.mktemp("dds")
    tmap = yaml.safe_load(conf_path("data", "topics", "default.yaml").read_text())
    tmap.update(name="dds_test", pwm="/recorded/cmd_pwm")  # the log's PWM, not the node's own
    (tmp / "topics.yaml").write_text(yaml.safe_dump(tmap))
    (tmp / "runtime.yaml").write_text(yaml.safe_dump(SETTINGS))
    domain = 100 + os.getpid() % 100
    summary = tmp / "node.json"
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONWARNINGS="ignore")
    env.pop("CYCLONEDDS_URI", None)
    node = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vinet_lightning.runtime.dds_node",
            "--bundle",
            str(bundle),
            "--topics",
            str(tmp / "topics.yaml"),
            "--settings",
            str(tmp / "runtime.yaml"),
            "--domain",
            str(domain),
            "--json",
            str(summary),
            "--activate",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    probe = DdsBus(domain)
    probe.reader("pwm", "/cmd_pwm", "vinet_msgs/msg/TrackPwm")
    probe.reader("pred", "/terrain/classification", "vision_msgs/msg/Classification")
    probe.reader("events", "/runtime/events", "std_msgs/msg/String")
    probe.reader("diag", "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
    probe.reader("cmd_vel", "/cmd_vel", "geometry_msgs/msg/Twist")
    probe.reader("plan", "/runtime/plan", "nav_msgs/msg/Path")
    # a publisher of another type on the IMU topic: DDS never matches it with the node's reader
    stray = DdsBus(domain)
    stray.writer("s", "/imu/data", "std_msgs/msg/String", "sensor")
    got = {k: [] for k in probe.readers}
    res: dict = {}

    def publish():
        res["r"] = publish_log(
            log,
            "default",
            tmp / "topics.yaml",
            domain_id=domain,
            say=None,
            blackout={"camera": BLACKOUT},
            wait_s=120,
            duration_s=DURATION,
        )

    th = threading.Thread(target=publish)
    th.start()
    from vinet_lightning.runtime.dds_types import make_message

    t_stop = None
    try:
        while True:
            probe.wait(0.05)
            for k in got:
                for m in probe.take(k):
                    got[k].append((time.time(), m))
            stray.writers["s"].write(make_message("std_msgs/msg/String", {"data": "not an imu"}))
            if not th.is_alive() and t_stop is None:
                t_stop = time.time() + 2.5  # the replayer has left: watch the node stop
            if t_stop is not None and time.time() > t_stop:
                break
            if node.poll() is not None:
                break
        # a late joiner (the node has been up for seconds): the latched LabelInfo still comes
        late = DdsBus(domain)
        late.reader("labels", "/terrain/label_info", "vision_msgs/msg/LabelInfo", "static")
        got["labels"] = []
        t_end = time.time() + 20
        while not got["labels"] and time.time() < t_end and node.poll() is None:
            late.wait(0.1)
            got["labels"] += [(time.time(), m) for m in late.take("labels")]
        late.close()
    finally:
        th.join()
        node.send_signal(signal.SIGTERM)
        try:
            out, _ = node.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            node.kill()
            out, _ = node.communicate()
        probe.close()
        stray.close()
    assert node.returncode == 0, out
    return got, res["r"], json.loads(summary.read_text()), out, tmp


def _t(m) -> float:
    return int(m.header.stamp.sec) + int(m.header.stamp.nanosec) * 1e-9


def test_node_predicts_on_the_wire_what_replay_predicts(wire, robot_bundle, log, tmp_path):
    got, pub, summary, out, tmp = wire
    assert "dds node /vinet_terrain on domain" in out
    settings = load_runtime_settings(tmp / "runtime.yaml")
    ref = replay(robot_bundle, log, settings, say=None, blackout={"camera": BLACKOUT})
    t0 = ref.steps[0].t
    want = {
        round(s.prediction.t - pub.t_log0, 2): s.prediction
        for s in ref.steps
        if s.prediction and s.prediction.t - pub.t_log0 <= DURATION - 1
    }
    have = {round((_t(m) - pub.t_wall0) * pub.rate, 2): m for _, m in got["pred"]}
    common = set(want) & set(have)
    # a real-time node on a loaded machine may skip or expire a frame that replay (which waits
    # for nothing) perceives; every frame it does perceive gives replay's numbers
    assert len(want) >= 8 and len(common) >= 0.5 * len(want), (sorted(want), sorted(have), summary)
    late = summary["counts"].get("frames_expired", 0) + summary["counts"].get("frames_skipped", 0)
    assert len(common) + late + 2 >= len(want), (sorted(want), sorted(have), summary["counts"])
    for k in common:  # the same frame: the same class and probabilities
        res = have[k].results  # one ObjectHypothesis per class, class_id = str(index)
        assert [r.class_id for r in res] == [str(i) for i in range(len(robot_bundle.class_names))]
        scores = [r.score for r in res]
        assert robot_bundle.class_names[int(np.argmax(scores))] == want[k].terrain
        np.testing.assert_allclose(scores, want[k].probabilities, atol=1e-5)
    assert t0 >= pub.t_log0  # (the replay starts at its first odometry and IMU)
    # a command per tick at the control rate, ROS 2 TrackPwm on /cmd_pwm
    ts = np.array([_t(m) for _, m in got["pwm"]])
    assert len(ts) > 10 * DURATION and np.median(np.diff(ts)) == pytest.approx(0.05, abs=0.01)


def test_camera_blackout_gives_the_safe_stop_on_the_wire(wire):
    got, pub, _, _, _ = wire
    kinds = [json.loads(m.data)["kind"] for _, m in got["events"]]
    for k in ("camera_stale", "mode_hold", "mode_fallback", "mode_stop", "camera_recovered"):
        assert k in kinds, (k, kinds)
    rel = [((_t(m) - pub.t_wall0) * pub.rate, (m.left, m.right)) for _, m in got["pwm"]]
    a, b = BLACKOUT
    stop_from = a + SETTINGS["stop_after_s"] + 0.8  # stopped, and decelerated within Δu
    stopped = [p for t, p in rel if stop_from <= t < b]
    assert stopped and all(p == (0.0, 0.0) for p in stopped[-5:])
    assert any(p != (0.0, 0.0) for t, p in rel if b + 1.0 < t < DURATION)  # driving again
    assert any(p != (0.0, 0.0) for t, p in rel if 1.0 < t < a)


def test_publisher_leaving_is_an_event_and_the_node_stops_safely(wire):
    got, _, summary, _, _ = wire
    ev = [json.loads(m.data) for _, m in got["events"]]
    left = [e for e in ev if e["kind"] == "publisher_left"]
    assert {e["detail"].split(":")[0] for e in left} >= {"/imu/data", "/odom"}
    t_left = min(e["t"] for e in left)
    after = [m for _, m in got["pwm"] if _t(m) > t_left + 1.0]
    assert after and all((m.left, m.right) == (0.0, 0.0) for m in after)
    # the stray String publisher on the IMU topic never reached the node: no crash, no fault
    assert summary["counts"].get("bad_message", 0) == 0
    assert summary["counts"].get("wrong_type", 0) == 0
    for k in ("wire", "decode", "take", "pwm", "publish", "added"):
        assert summary["dds"][k]["n"] > 0
    assert summary["state"] == "active"


@pytest.mark.slow  # ≈30 s on 2 loaded cores (process start, the log read, 4 s of publishing)
def test_replay_publish_cli_plays_a_log_onto_the_wire(log, tmp_path):
    """``runtime --replay LOG --publish``: the log's topics, ROS 2 typed, stamps moved to now."""
    from vinet_lightning.runtime.dds_bus import DdsBus

    domain = 1 + os.getpid() % 99
    probe = DdsBus(domain)
    probe.reader("imu", "/imu/data", "sensor_msgs/msg/Imu", "sensor_in")
    probe.reader("odom", "/odom", "nav_msgs/msg/Odometry", "sensor_in")
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONWARNINGS="ignore")
    env.pop("CYCLONEDDS_URI", None)
    cmd = [
        sys.executable,
        "-m",
        "vinet_lightning.runtime",
        "--bundle",
        str(tmp_path / "unused"),
        "--replay",
        str(log),
        "--publish",
        "--topics",
        "default",
        "--domain",
        str(domain),
        "--rate",
        "5",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    got: dict[str, list] = {"imu": [], "odom": []}
    try:
        while proc.poll() is None:
            probe.wait(0.05)
            for k in got:
                got[k] += [(time.time(), m) for m in probe.take(k)]
        for k in got:
            got[k] += [(time.time(), m) for m in probe.take(k)]
    finally:
        out = proc.communicate(timeout=30)[0]
        probe.close()
    assert proc.returncode == 0, out
    assert "published " in out and "imu 2000" in out
    assert len(got["imu"]) >= 1900 and len(got["odom"]) >= 950  # best effort on loopback
    stamps = np.array([_t(m) for _, m in got["imu"]])
    ages = np.array([t for t, _ in got["imu"]]) - stamps
    assert np.all(np.diff(stamps) > 0) and np.median(ages) < 0.5  # restamped to now, in order
    # 20 s of log at 5x real time: about 4 s of stamps
    assert 3.5 < stamps[-1] - stamps[0] < 4.5


def _levels(got, stage):
    """[(seconds into the published log, level, message)] of one /diagnostics stage."""
    _, pub, *_ = got
    out = []
    for _, arr in got[0]["diag"]:
        for st in arr.status:
            if st.name == f"vinet_terrain: {stage}":
                out.append(((_t(arr) - pub.t_wall0) * pub.rate, int(st.level), st.message))
    return out


def test_diagnostics_warn_on_a_stale_camera_and_error_on_fallback(wire):
    got = wire
    a, b = BLACKOUT
    inputs, fallback = _levels(got, "inputs"), _levels(got, "fallback")
    stages = {st.name for _, arr in got[0]["diag"] for st in arr.status}
    assert stages == {
        f"vinet_terrain: {s}" for s in ("inputs", "perception", "nmpc", "fallback", "bundle")
    }
    # about 1 Hz
    ts = sorted({round(t, 3) for t, _, _ in inputs})
    assert len(ts) >= DURATION - 3 and 0.7 < np.median(np.diff(ts)) < 1.3
    warn = [m for t, lvl, m in inputs if a + 0.6 < t < b and lvl == 1]
    assert warn and all("camera stale" in m for m in warn), inputs
    err = [m for t, lvl, m in fallback if a + SETTINGS["fallback_after_s"] + 0.3 < t < b]
    assert err and any(lvl == 2 for t, lvl, _ in fallback if a < t < b), fallback
    assert any(lvl == 0 for t, lvl, _ in inputs if 1.0 < t < a), inputs  # fresh before it
    assert any(lvl == 0 for t, lvl, _ in fallback if b + 1.5 < t < DURATION), fallback
    bundle = [st for _, arr in got[0]["diag"] for st in arr.status if st.name.endswith("bundle")]
    assert bundle[-1].level == 0 and {kv.key for kv in bundle[-1].values} >= {"model", "path"}


def test_a_late_joiner_receives_the_latched_label_info(wire, robot_bundle):
    got = wire[0]
    assert got["labels"], "no LabelInfo for a reader that joined late"
    m = got["labels"][-1][1]
    assert [(c.class_id, c.class_name) for c in m.class_map] == list(
        enumerate(robot_bundle.class_names)
    )


def test_the_standard_messages_on_the_wire_decode_in_rosbags_from_an_mcap(wire, tmp_path):
    """Each standard type the node published, as taken off the wire, written to an MCAP with our
    definitions and read back by rosbags (a third-party reader)."""
    from mcap_ros2.writer import Writer
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from vinet_lightning.msgs import MSGDEFS
    from vinet_lightning.runtime.dds_types import message_dict

    got = wire[0]
    kinds = {
        "pred": ("/terrain/classification", "vision_msgs/msg/Classification"),
        "labels": ("/terrain/label_info", "vision_msgs/msg/LabelInfo"),
        "diag": ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
        "cmd_vel": ("/cmd_vel", "geometry_msgs/msg/Twist"),
        "plan": ("/runtime/plan", "nav_msgs/msg/Path"),
        "events": ("/runtime/events", "std_msgs/msg/String"),
    }
    path = tmp_path / "wire.mcap"
    sent = {}
    with path.open("wb") as fh:
        w = Writer(fh)
        for k, (topic, typ) in kinds.items():
            schema = w.register_msgdef(typ, MSGDEFS[typ])
            m = got[k][-1][1]
            sent[topic] = message_dict(typ, m)
            w.write_message(topic, schema, sent[topic], log_time=1, publish_time=1)
        w.finish()
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        back = {c.topic: reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    assert set(back) == set(sent)
    cls, want = back["/terrain/classification"], sent["/terrain/classification"]["results"]
    assert [r.class_id for r in cls.results] == [r["class_id"] for r in want]
    assert [r.score for r in cls.results] == pytest.approx([r["score"] for r in want])
    assert [c.class_name for c in back["/terrain/label_info"].class_map] == [
        c["class_name"] for c in sent["/terrain/label_info"]["class_map"]
    ]
    diag = back["/diagnostics"]
    assert [(s.name, s.level) for s in diag.status] == [
        (s["name"], s["level"]) for s in sent["/diagnostics"]["status"]
    ]
    assert len(back["/runtime/plan"].poses) == len(sent["/runtime/plan"]["poses"]) > 0
