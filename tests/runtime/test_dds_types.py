"""ROS 2 DDS types made from msgs.py: names, CDR round trips, the shipped vinet_msgs package in
step with msgs.py (that the DDS/live modules import no training stack: tests/runtime/test_imports.py)."""

from __future__ import annotations

from importlib import resources

import pytest

from vinet_lightning.msgs import MSGDEFS
from vinet_lightning.runtime.dds_types import (
    dds_topic,
    dds_type,
    dds_type_name,
    idl_text,
    make_message,
    message_dict,
    ros_type_name,
)


def test_ros2_names():
    assert dds_topic("/cmd_pwm") == "rt/cmd_pwm"
    assert dds_topic("/camera/image/compressed") == "rt/camera/image/compressed"
    assert dds_type_name("vinet_msgs/msg/TrackPwm") == "vinet_msgs::msg::dds_::TrackPwm_"
    assert ros_type_name("sensor_msgs::msg::dds_::Imu_") == "sensor_msgs/msg/Imu"
    with pytest.raises(ValueError, match="not a ROS 2 DDS type name"):
        ros_type_name("Imu")
    with pytest.raises(ValueError, match="no definition of foo_msgs/msg/Bar"):
        dds_type("foo_msgs/msg/Bar")


@pytest.mark.parametrize("ros_type", sorted(MSGDEFS))
def test_every_message_round_trips_through_cdr(ros_type):
    cls = dds_type(ros_type)
    assert cls.__idl_typename__ == dds_type_name(ros_type)
    m = make_message(ros_type, {})
    back = cls.deserialize(m.serialize())
    assert message_dict(ros_type, back) == message_dict(ros_type, m)


def test_cdr_bytes_are_what_the_mcap_writer_writes():
    """The same message through our DDS type and through mcap_ros2's CDR writer: same bytes."""
    import io

    from mcap.reader import make_reader
    from mcap_ros2.writer import Writer

    d = {
        "header": {"stamp": {"sec": 12, "nanosec": 5}, "frame_id": "base_link"},
        "left": 0.25,
        "right": -0.5,
    }
    buf = io.BytesIO()
    w = Writer(buf)
    schema = w.register_msgdef("vinet_msgs/msg/TrackPwm", MSGDEFS["vinet_msgs/msg/TrackPwm"])
    w.write_message("/cmd_pwm", schema, d, log_time=1, publish_time=1)
    w.finish()
    buf.seek(0)
    raw = next(make_reader(buf).iter_messages())[2].data
    assert make_message("vinet_msgs/msg/TrackPwm", d).serialize() == raw


def test_shipped_vinet_msgs_package_matches_msgs_py():
    pkg = resources.files("vinet_lightning.runtime") / "ros2" / "vinet_msgs"
    for t in ("vinet_msgs/msg/TrackPwm", "vinet_msgs/msg/TerrainPrediction"):
        name = t.split("/")[-1]
        main = MSGDEFS[t].split("\n=")[0].strip()
        assert (pkg / "msg" / f"{name}.msg").read_text().strip() == main
        assert (pkg / "idl" / f"{name}.idl").read_text() == idl_text(t)
    cmake = (pkg / "CMakeLists.txt").read_text()
    assert '"msg/TrackPwm.msg"' in cmake and '"msg/TerrainPrediction.msg"' in cmake
    assert "<name>vinet_msgs</name>" in (pkg / "package.xml").read_text()
