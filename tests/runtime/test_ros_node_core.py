"""The ROS node's core (runtime/node_core.py) driven with rosbags-typed messages of a recorded log,
in the log's order and in hostile ones: IMU before /tf_static, no CameraInfo, frozen odometry,
wrong types and unreadable messages. The rclpy and DDS nodes are thin transports around it."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from vinet_lightning.logs.topics import Intrinsics, load_topic_map
from vinet_lightning.runtime.node_core import NodeCore
from vinet_lightning.runtime.replay import replay


@pytest.fixture(scope="module")
def rosbags_log(log):
    """(typestore, [(t_s, topic, msg)] in log order) of the session's recorded log."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    out = []
    with AnyReader([log], default_typestore=ts) as reader:
        for conn, t, raw in reader.messages():
            out.append((t * 1e-9, conn.topic, reader.deserialize(raw, conn.msgtype)))
    return ts, out


def _path(ts, msgs, topic="/odom"):
    """A rosbags nav_msgs/Path of the log's odometry (the reference the robot drove)."""
    T = ts.types
    poses = []
    for _, tp, m in msgs:
        if tp == topic:
            poses.append(T["geometry_msgs/msg/PoseStamped"](header=m.header, pose=m.pose.pose))
    return T["nav_msgs/msg/Path"](header=poses[0].header, poses=poses)


def _drive(core, msgs, t_end=None, skip=(), hz=20.0, extra=()):
    """Feed messages in the given order at their times, ticking at ``hz`` in between: returns
    the tick outputs [(out, msgs)]."""
    by_topic = {topic: s for s, (topic, _) in core.inputs().items()}
    items = sorted([*msgs, *extra], key=lambda x: x[0])
    t0 = items[0][0]
    t_next, outs = t0, []
    for t, topic, m in items:
        if t_end is not None and t > t_end:
            break
        while t_next <= t:
            outs.append(core.tick(t_next))
            t_next += 1.0 / hz
        if topic in by_topic and topic not in skip:
            core.on_message(by_topic[topic], m, t)
    return outs


def test_core_in_log_order_predicts_what_replay_predicts(robot_bundle, log, settings, rosbags_log):
    ts, msgs = rosbags_log
    tmap = load_topic_map("default")
    core = NodeCore(robot_bundle, settings, tmap, pwm_self=False)  # the log's PWM, as replay
    plan = (msgs[0][0], "/plan", _path(ts, msgs))
    outs = _drive(core, msgs, extra=[plan])
    got = [d for _, ms in outs for k, d in ms if k == "classification"]
    ref = replay(robot_bundle, log, settings, say=None)
    want = {round(s.prediction.t, 3): s.prediction for s in ref.steps if s.prediction}
    have = {
        round(d["header"]["stamp"]["sec"] + d["header"]["stamp"]["nanosec"] * 1e-9, 3): d
        for d in got
    }
    common = set(have) & set(want)
    assert len(common) >= 0.9 * len(want) and len(want) > 20
    for t in common:  # the same frames give the same inputs, so the same outputs
        scores = [r["score"] for r in have[t]["results"]]  # class_id = str(index), in order
        assert [r["class_id"] for r in have[t]["results"]] == [str(k) for k in range(len(scores))]
        assert robot_bundle.class_names[int(np.argmax(scores))] == want[t].terrain
        np.testing.assert_allclose(scores, want[t].probabilities, atol=1e-6)
    # every tick publishes a command; driving (non-zero PWM) once the inputs are in
    assert all(any(k == "cmd_pwm" for k, _ in ms) for _, ms in outs)
    assert any(o.status == "ok" and o.pwm != (0.0, 0.0) for o, _ in outs)


def test_imu_before_tf_waits_with_a_safe_stop_then_rotates_the_buffered_imu(
    robot_bundle, settings, rosbags_log
):
    ts, msgs = rosbags_log
    tmap = load_topic_map("default")
    core = NodeCore(robot_bundle, settings, tmap)
    # a mount rotated 90° about z, so that an unrotated IMU would show
    tf = copy.deepcopy(next(m for _, tp, m in msgs if tp == "/tf_static"))
    for tr in tf.transforms:
        if tr.child_frame_id == "imu_link":
            tr.transform.rotation.z, tr.transform.rotation.w = (
                math.sin(math.pi / 4),
                math.cos(math.pi / 4),
            )
    rest = [x for x in msgs if x[1] != "/tf_static"]
    t0 = rest[0][0]
    plan = (t0, "/plan", _path(ts, msgs))
    before = _drive(core, rest, t_end=t0 + 2.0, extra=[plan])
    assert core.loop is None  # no mount: no loop, and the IMU is kept, not fed unrotated
    assert all(o.status == "waiting" and o.pwm == (0.0, 0.0) for o, _ in before)
    waits = [e.detail for e in core.events.events if e.kind == "waiting"]
    assert any("IMU mount" in w and "imu_link" in w for w in waits)
    n_buf = len(core._imu_buf)
    assert n_buf > 150
    t_tf = t0 + 2.0
    core.on_message("tf_static", tf, t_tf)
    out, _ = core.tick(t_tf + 0.01)
    assert core.loop is not None
    np.testing.assert_allclose(core.loop.imu.r_bi, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    # the buffered samples went in (rotated by the loop's own IMU path)
    assert core.loop.imu.t_imu == pytest.approx(
        max(t for t, tp, _ in rest if tp == "/imu/data" and t <= t_tf), abs=1e-6
    )
    assert out.status == "ok"  # odometry and plan were already in: it drives at once


def test_no_camera_info_waits_then_the_topic_map_intrinsics_serve(
    robot_bundle, settings, rosbags_log
):
    ts, msgs = rosbags_log
    plan = (msgs[0][0], "/plan", _path(ts, msgs))
    core = NodeCore(robot_bundle, settings, load_topic_map("default"))
    outs = _drive(core, msgs, t_end=msgs[0][0] + 4.0, skip=("/camera/camera_info",), extra=[plan])
    assert core.loop is None and all(o.pwm == (0.0, 0.0) for o, _ in outs)
    assert any("no CameraInfo" in e.detail for e in core.events.events if e.kind == "waiting")
    ci = next(m for _, tp, m in msgs if tp == "/camera/camera_info")
    tmap = dataclasses.replace(
        load_topic_map("default"),
        camera_intrinsics=Intrinsics(
            int(ci.width),
            int(ci.height),
            tuple(float(v) for v in ci.k),
            tuple(float(v) for v in ci.d),
        ),
    )
    core = NodeCore(robot_bundle, settings, tmap)
    outs = _drive(core, msgs, t_end=msgs[0][0] + 6.0, skip=("/camera/camera_info",), extra=[plan])
    assert core.loop is not None
    np.testing.assert_array_equal(core.cam.k, np.asarray(ci.k).reshape(3, 3))
    assert core.events.counts["predictions"] > 0


def test_frozen_odometry_is_a_fault_with_a_safe_stop_and_recovers(
    robot_bundle, settings, rosbags_log
):
    ts, msgs = rosbags_log
    plan = (msgs[0][0], "/plan", _path(ts, msgs))
    t0 = msgs[0][0]
    frozen = None
    hostile = []
    for t, tp, m in msgs:  # from 6 s to 9 s, odometry repeats its last message (same stamp)
        if tp == "/odom" and t0 + 6 <= t < t0 + 9:
            frozen = frozen or m
            hostile.append((t, tp, frozen))
        else:
            hostile.append((t, tp, m))
    core = NodeCore(robot_bundle, settings, load_topic_map("default"))
    outs = _drive(core, hostile, t_end=t0 + 12, extra=[plan])
    ev = [(e.t - t0, e.kind) for e in core.events.events if e.kind.startswith("odom_")]
    assert [k for _, k in ev] == ["odom_stale", "odom_recovered"]
    assert 6 + settings.sensor_timeout_s - 0.1 <= ev[0][0] <= 6 + settings.sensor_timeout_s + 0.2
    assert 8.9 <= ev[1][0] <= 9.2
    stale = [o for o, _ in outs if t0 + 6.7 < o.t < t0 + 8.9]
    assert stale and all(o.pwm == (0.0, 0.0) and o.status == "waiting" for o in stale)
    assert any(o.pwm != (0.0, 0.0) for o, _ in outs if o.t > t0 + 9.5)


def test_wrong_types_and_unreadable_messages_are_counted_faults(
    robot_bundle, settings, rosbags_log
):
    ts, msgs = rosbags_log
    core = NodeCore(robot_bundle, settings, load_topic_map("default"))
    twist = next(m for _, tp, m in msgs if tp == "/odom").twist.twist  # a geometry_msgs/Twist
    core.on_message("imu", twist, 1.0)
    one_pose = _path(ts, msgs)
    one_pose.poses = one_pose.poses[:1]
    core.on_message("plan", one_pose, 1.0)
    ci = copy.deepcopy(next(m for _, tp, m in msgs if tp == "/camera/camera_info"))
    ci.k = np.zeros(9)
    core.on_message("camera_info", ci, 1.0)
    c = core.events.counts
    assert c["wrong_type"] == 1 and c["bad_message"] == 2
    details = [e.detail for e in core.events.events]
    assert any("/imu/data: got geometry_msgs/msg/Twist" in d for d in details)
    assert any(d.startswith("/plan: ValueError") for d in details)
    assert any("all-zero K" in d for d in details)
    out, pub = core.tick(2.0)  # nothing usable: a safe stop, published
    assert (
        out.pwm == (0.0, 0.0)
        and ("cmd_pwm", {"header": pub[-3][1]["header"], "left": 0.0, "right": 0.0}) in pub
    )
