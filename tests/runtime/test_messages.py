"""The ROS 2 node's message conversions, on rosbags' types of the same messages: inputs read as
the training pipeline reads them; outputs fill real message objects."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from vinet_lightning.logs.reader import read_log
from vinet_lightning.logs.streams import extract_streams
from vinet_lightning.logs.topics import load_topic_map
from vinet_lightning.preprocess.geometry import StaticTf
from vinet_lightning.preprocess.samples import sensor_models
from vinet_lightning.runtime import messages as M


def _rosbags_messages(path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    got: dict[str, list] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        for conn, t, raw in reader.messages():
            got.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return got


def test_inputs_from_rosbags_messages_equal_the_pipeline_streams(log):
    tmap = load_topic_map("default")
    rb = _rosbags_messages(log)
    data = read_log(log, set(tmap.streams().values()))
    st = extract_streams(data, tmap, require=("odom", "imu"))
    imu = np.array([M.imu_sample(m) for _, m in rb[tmap.imu]])
    np.testing.assert_array_equal(imu, st.imu[:, 1:])
    odom = np.array([M.odom_sample(m) for _, m in rb[tmap.odom]])
    np.testing.assert_array_equal(odom, st.odom[:, 1:])
    tf = StaticTf()
    tf.add_messages(rb[tmap.tf_static])
    cam = M.camera_model(rb[tmap.camera_info][0][1], tf, tmap.base_frame)
    cams, r_bi = sensor_models(data, tmap)
    for f in ("k", "d", "r_cb", "t_cb"):
        np.testing.assert_array_equal(getattr(cam, f), getattr(cams[0], f))
    assert (cam.width, cam.height) == (cams[0].width, cams[0].height)
    frame = str(rb[tmap.imu][0][1].header.frame_id)
    np.testing.assert_array_equal(M.imu_rotation(frame, tf, tmap.base_frame), r_bi)
    with pytest.raises(ValueError, match="no transform"):
        M.camera_model(rb[tmap.camera_info][0][1], StaticTf(), tmap.base_frame)


def test_outputs_fill_rosbags_message_objects(bundle, log, tmp_path):
    from vinet_lightning.runtime.__main__ import main

    out = tmp_path / "o.mcap"
    assert main(["--bundle", str(bundle), "--replay", str(log), "--out", str(out), "--quiet"]) == 0
    rb = _rosbags_messages(out)
    pwm = copy.deepcopy(rb["/cmd_pwm"][0][1])
    M.fill(pwm, M.track_pwm_message(12.5, (0.25, -0.5)))
    assert (pwm.left, pwm.right) == (0.25, -0.5)
    assert (pwm.header.stamp.sec, pwm.header.stamp.nanosec) == (12, 500_000_000)
    tw = M.fill(copy.deepcopy(rb["/cmd_vel"][0][1]), M.twist_message([0.3, -0.1]))
    assert (tw.linear.x, tw.angular.z) == (0.3, -0.1)
    # a reference Path with stamped poses (a straight line at 0.4 m/s, then a turn)
    path = copy.deepcopy(rb["/plan"][0][1])
    t = np.arange(10) * 0.1
    states = np.stack([0.4 * t, 0 * t, np.where(t > 0.5, 0.2 * (t - 0.5), 0.0)], 1)
    d = M.path_message(0.0, states, "odom")
    for k, p in enumerate(d["poses"]):
        p["header"] = {"stamp": {"sec": 0, "nanosec": round(t[k] * 1e9)}, "frame_id": "odom"}
    M.fill(path, d, lambda parent, name: copy.deepcopy(parent.poses[0]))
    assert len(path.poses) == 10 and path.poses[3].pose.position.x == pytest.approx(0.12)
    rows = M.path_reference_rows(path)
    np.testing.assert_allclose(rows[:, 0], t, atol=1e-9)
    np.testing.assert_allclose(rows[:5, 4], 0.4, rtol=1e-6)
    np.testing.assert_allclose(rows[:, 3], states[:, 2], atol=1e-12)
    assert rows[-2, 5] == pytest.approx(0.2) and math.isclose(rows[0, 5], 0.0, abs_tol=1e-12)
