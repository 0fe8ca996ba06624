"""``msgs.odometry``: the one nav_msgs/Odometry builder (recorder, synthetic logs, BorealTC import)
written with mcap_ros2, decoded by rosbags (a third-party reader) and read back as streams."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mcap_ros2.writer import Writer

from vinet_lightning.logs.streams import load_streams
from vinet_lightning.msgs import MSGDEFS, odometry

T0 = 1_700_000_000 * 10**9
ROWS = [(0.0, 0.0, 0.0, 0.3, 0.0), (1.5, -2.0, 2.5, 0.4, 0.25), (3.0, 1.0, -3.0, -0.2, -0.5)]


@pytest.fixture
def odom_log(tmp_path):
    path = tmp_path / "odom.mcap"
    cov = [float(k) for k in range(36)]
    with path.open("wb") as fh:
        w = Writer(fh)
        schema = w.register_msgdef("nav_msgs/msg/Odometry", MSGDEFS["nav_msgs/msg/Odometry"])
        for k, (x, y, yaw, v, om) in enumerate(ROWS):
            msg = odometry(T0 + k * 10**8, x, y, yaw, v, om, twist_covariance=cov if k else None)
            w.write_message("/odom", schema, msg, log_time=T0 + k * 10**8)
        w.finish()
    return path


def test_the_builder_fills_every_field_with_floats():
    m = odometry(5, 1, 2, math.pi / 2, 3, 4, frame_id="map", child_frame_id="base")
    assert m["header"] == {"stamp": {"sec": 0, "nanosec": 5}, "frame_id": "map"}
    assert m["child_frame_id"] == "base"
    pose, twist = m["pose"]["pose"], m["twist"]["twist"]
    assert pose["position"] == {"x": 1.0, "y": 2.0, "z": 0.0}
    q = pose["orientation"]
    assert (q["x"], q["y"]) == (0.0, 0.0)
    assert q["z"] == pytest.approx(math.sqrt(0.5)) and q["w"] == pytest.approx(math.sqrt(0.5))
    assert twist == {
        "linear": {"x": 3.0, "y": 0.0, "z": 0.0},
        "angular": {"x": 0.0, "y": 0.0, "z": 4.0},
    }
    assert m["pose"]["covariance"] == [0.0] * 36 == m["twist"]["covariance"]
    assert all(type(v) is float for v in (*pose["position"].values(), *twist["linear"].values()))


def test_odometry_decodes_in_rosbags_with_its_covariance(odom_log):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([odom_log], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    assert [m.header.stamp.nanosec for m in msgs] == [0, 100_000_000, 200_000_000]
    assert msgs[1].pose.pose.position.x == 1.5 and msgs[1].twist.twist.angular.z == 0.25
    assert np.array_equal(msgs[0].twist.covariance, np.zeros(36))
    assert np.array_equal(msgs[2].twist.covariance, np.arange(36.0))


def test_odometry_reads_back_as_the_same_stream(odom_log):
    s = load_streams(odom_log)
    assert s.odom.shape == (3, 6)
    np.testing.assert_allclose(s.odom[:, 1:], np.array(ROWS), atol=1e-12)  # x, y, yaw, v, w
    # seconds of the log time base (float64 near 1.7e9 s: steps of 2.4e-7 s)
    np.testing.assert_allclose(s.odom[:, 0] - s.odom[0, 0], [0.0, 0.1, 0.2], atol=1e-6)
