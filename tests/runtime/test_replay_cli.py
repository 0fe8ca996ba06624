"""``python -m vinet_lightning.runtime --bundle B --replay LOG --out F.mcap``: decisions, the
latency table, and an output log that mcap's ROS 2 decoder and rosbags both read."""

from __future__ import annotations

import json

import numpy as np

from vinet_lightning.runtime.__main__ import main

TOPICS = {
    "/terrain/prediction": "vinet_msgs/msg/TerrainPrediction",
    "/controller/active": "std_msgs/msg/String",
    "/plan": "nav_msgs/msg/Path",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/cmd_pwm": "vinet_msgs/msg/TrackPwm",
    "/runtime/events": "std_msgs/msg/String",
}


def _read_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, ch, msg, dec in reader.iter_decoded_messages():
            out.setdefault(ch.topic, []).append((msg.log_time, dec))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    return out, meta


def test_replay_cli_prints_decisions_and_latency_and_writes_mcap(bundle, log, tmp_path, capsys):
    out = tmp_path / "runtime.mcap"
    js = tmp_path / "summary.json"
    assert (
        main(["--bundle", str(bundle), "--replay", str(log), "--out", str(out), "--json", str(js)])
        == 0
    )
    text = capsys.readouterr().out
    assert "classes black_carpet, concrete" in text
    for stage in ("perception", "nmpc", "gp", "step"):
        assert f"\n{stage} " in text  # the latency table's rows
    assert "p50 ms" in text and "p99 ms" in text and "max ms" in text
    summary = json.loads(js.read_text())
    n_steps = summary["latency"]["step"]["n"]
    n_pred = summary["counts"]["predictions"]
    assert n_steps > 300 and n_pred > 20

    msgs, meta = _read_mcap(out)
    assert set(msgs) == set(TOPICS)
    assert len(msgs["/cmd_pwm"]) == len(msgs["/cmd_vel"]) == len(msgs["/controller/active"])
    assert len(msgs["/cmd_pwm"]) == n_steps
    assert len(msgs["/terrain/prediction"]) == n_pred
    p = msgs["/terrain/prediction"][0][1]
    assert list(p.class_names) == ["black_carpet", "concrete", "grass", "soil", "mulch"]
    assert len(p.probabilities) == 5 and abs(sum(p.probabilities) - 1) < 1e-4
    assert p.terrain == p.class_names[p.class_index]
    assert all(m.data in p.class_names for _, m in msgs["/controller/active"])
    assert len(msgs["/plan"][0][1].poses) == 20  # the NMPC's horizon
    counts = json.loads(meta["runtime"]["counts"])
    assert counts["predictions"] == n_pred

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    got: dict[str, list] = {}
    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TOPICS
        for conn, _t, raw in reader.messages():
            got.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    assert {k: len(v) for k, v in got.items()} == {k: len(v) for k, v in msgs.items()}
    pwm_rb = np.array([[m.left, m.right] for m in got["/cmd_pwm"]])
    pwm_mc = np.array([[m.left, m.right] for _, m in msgs["/cmd_pwm"]])
    np.testing.assert_array_equal(pwm_rb, pwm_mc)
    assert list(got["/terrain/prediction"][0].class_names) == list(p.class_names)


def test_bad_arguments_are_one_clear_error(bundle, log, tmp_path, capsys):
    import pytest

    with pytest.raises(SystemExit) as e:
        main(["--bundle", str(tmp_path / "nope"), "--replay", str(log)])
    assert e.value.code == 2
    assert "not a robot bundle" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["--bundle", str(bundle), "--replay", str(tmp_path / "missing.mcap")])
    assert e.value.code == 2 and "missing.mcap" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["--bundle", str(bundle), "--replay", str(log), "--blackout", "lidar:1:2"])
    assert e.value.code == 2 and "--blackout lidar" in capsys.readouterr().err
