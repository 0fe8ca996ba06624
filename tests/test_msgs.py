"""Our message definitions round-trip through mcap_ros2 and decode in rosbags (a third-party reader)."""

from __future__ import annotations

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer

from vinet_lightning.msgs import MSGDEFS


@pytest.fixture
def one_of_each(tmp_path):
    path = tmp_path / "all.mcap"
    stamp = {"sec": 3, "nanosec": 7}
    samples = {
        "vinet_msgs/msg/TrackPwm": {
            "header": {"stamp": stamp, "frame_id": "base_link"},
            "left": 0.5,
            "right": -0.25,
        },
        "vinet_msgs/msg/TerrainPrediction": {
            "header": {"stamp": stamp, "frame_id": "base_link"},
            "terrain": "mulch",
            "class_index": 4,
            "confidence": 0.75,
            "class_names": ["a", "b"],
            "probabilities": [0.25, 0.75],
        },
        "std_msgs/msg/String": {"data": "grass"},
        "geometry_msgs/msg/Twist": {"linear": {"x": 0.3}, "angular": {"z": -0.1}},
    }
    with path.open("wb") as fh:
        writer = Writer(fh)
        for name, msg in samples.items():
            schema = writer.register_msgdef(name, MSGDEFS[name])
            writer.write_message(f"/{name.split('/')[-1]}", schema, msg, log_time=3_000_000_007)
        writer.finish()
    return path, samples


def test_mcap_ros2_roundtrip(one_of_each):
    path, samples = one_of_each
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        got = {schema.name: msg for schema, _, _, msg in reader.iter_decoded_messages()}
    assert got["vinet_msgs/msg/TrackPwm"].right == pytest.approx(-0.25)
    assert list(got["vinet_msgs/msg/TerrainPrediction"].class_names) == ["a", "b"]
    assert got["std_msgs/msg/String"].data == "grass"
    assert set(got) == set(samples)


def test_rosbags_reads_project_types(one_of_each):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path, _ = one_of_each
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        msgs = {c.msgtype: reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    assert msgs["vinet_msgs/msg/TrackPwm"].left == pytest.approx(0.5)
    assert msgs["vinet_msgs/msg/TerrainPrediction"].probabilities.tolist() == pytest.approx(
        [0.25, 0.75]
    )


@pytest.mark.parametrize(
    "name", ["diagnostic_msgs/msg/DiagnosticArray", "lifecycle_msgs/msg/TransitionEvent"]
)
def test_standard_definitions_are_rosbags_own(name):
    """diagnostic_msgs and lifecycle_msgs are rosbags' ROS 2 Humble definitions, section by
    section (its Header spells the stamp ``time``; ours, as every type here, builtin_interfaces)."""
    import re

    from rosbags.typesys import Stores, get_typestore

    def sections(text):
        out = {}
        for k, sec in enumerate(re.split(r"^=+\s*$", text, flags=re.M)):
            lines = sec.strip().splitlines()
            if k == 0:
                out[name] = lines
            else:
                out[lines[0][5:]] = lines[1:]
        return out

    theirs = sections(get_typestore(Stores.ROS2_HUMBLE).generate_msgdef(name)[0])
    ours = sections(MSGDEFS[name])
    if theirs.pop("std_msgs/Header", None) is not None:
        assert ours.pop("std_msgs/Header") == ["builtin_interfaces/Time stamp", "string frame_id"]
        assert ours.pop("builtin_interfaces/Time") == ["int32 sec", "uint32 nanosec"]
    assert ours == theirs


def test_vision_msgs_decode_in_rosbags(tmp_path):
    """vision_msgs (not in rosbags' store) registered from the MCAP's own schema."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = tmp_path / "v.mcap"
    hdr = {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "base_link"}
    msgs = {
        "vision_msgs/msg/Classification": {
            "header": hdr,
            "results": [{"class_id": "0", "score": 0.25}, {"class_id": "1", "score": 0.75}],
        },
        "vision_msgs/msg/LabelInfo": {
            "header": hdr,
            "class_map": [{"class_id": 0, "class_name": "grass"}],
            "threshold": 0.5,
        },
    }
    with path.open("wb") as fh:
        w = Writer(fh)
        for name, m in msgs.items():
            w.write_message("/" + name, w.register_msgdef(name, MSGDEFS[name]), m, log_time=1)
        w.finish()
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        got = {c.msgtype: reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    c = got["vision_msgs/msg/Classification"]
    assert [(r.class_id, r.score) for r in c.results] == [("0", 0.25), ("1", 0.75)]
    li = got["vision_msgs/msg/LabelInfo"]
    assert li.class_map[0].class_name == "grass" and li.threshold == pytest.approx(0.5)
