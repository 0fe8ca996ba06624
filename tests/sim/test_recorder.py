"""Recorded logs: every topic round-trips through mcap's ROS 2 decoder and through rosbags,
the metadata names world, seed and terrains, same seed -> same messages, writes are atomic."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from vinet_lightning.errors import UserError
from vinet_lightning.sim.camera import CameraModel
from vinet_lightning.sim.recorder import TOPICS, record
from vinet_lightning.sim.robot import load_robot
from vinet_lightning.sim.sensors import START_NS

ALL_TOPICS = {topic: typ for topic, typ in TOPICS.values()}


@pytest.fixture(scope="module")
def tracking_log(tmp_path_factory):
    """A 2 s pure-pursuit log on the transition world: every topic of the contract, /plan too."""
    out = tmp_path_factory.mktemp("trk") / "track.mcap"
    res = record("transition", out, duration_s=2.0, seed=4, driver="track:line")
    return out, res


def _decode_mcap(path):
    """{topic: [(log_time, schema name, decoded msg)]} and the metadata records."""
    by_topic: dict[str, list] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
            by_topic.setdefault(channel.topic, []).append((message.log_time, schema.name, msg))
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        summary = reader.get_summary()
    return by_topic, meta, summary


def _raw_messages(path):
    """Every message as (topic, log_time, raw CDR bytes), in file order."""
    with open(path, "rb") as fh:
        return [(c.topic, m.log_time, bytes(m.data)) for _, c, m in make_reader(fh).iter_messages()]


def test_mcap_ros2_decodes_every_topic(tracking_log):
    path, res = tracking_log
    msgs, meta, summary = _decode_mcap(path)
    assert set(msgs) == set(ALL_TOPICS)
    for topic, items in msgs.items():
        assert {name for _, name, _ in items} == {ALL_TOPICS[topic]}
        assert len(items) == res.counts[topic]
    # chunked and compressed, with a summary section (what indexed readers need)
    assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {"zstd"}
    assert summary.statistics.message_count == sum(res.counts.values())

    # the project's TrackPwm: the duties the simulator applied, stamped like the log time
    pwm = msgs["/cmd_pwm"]
    assert len(pwm) == 41  # 20 Hz over 2 s, both ends
    got = np.array([[m.left, m.right] for _, _, m in pwm])
    np.testing.assert_allclose(got, res.rollout.pwm, atol=1e-6)  # float32 on the wire
    assert np.abs(got).max() <= 1.0 and np.abs(got[5:]).max() > 0.05
    for t_log, _, m in pwm:
        assert m.header.frame_id == "base_link"
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t_log
    assert pwm[0][0] == START_NS

    imu = msgs["/imu/data"]
    assert len(imu) == 401 and imu[0][2].header.frame_id == "imu_link"
    az = np.array([m.linear_acceleration.z for _, _, m in imu])
    assert az.mean() == pytest.approx(9.81, abs=0.5)
    assert len(msgs["/odom"]) == 101  # 50 Hz
    odom = msgs["/odom"][-1][2]
    assert odom.child_frame_id == "base_link"
    assert odom.pose.pose.position.x == pytest.approx(res.rollout.pose[-1, 0], abs=0.01)

    # camera: JPEG frames of the configured size, intrinsics as CameraModel's
    robot = load_robot()
    frames = msgs["/camera/image/compressed"]
    assert len(frames) == res.frames == 11  # 5 Hz
    img = cv2.imdecode(np.frombuffer(bytes(frames[0][2].data), np.uint8), cv2.IMREAD_COLOR)
    assert frames[0][2].format == "jpeg"
    assert img.shape == (robot.camera.height, robot.camera.width, 3) and img.std() > 2
    info = msgs["/camera/camera_info"][0][2]
    np.testing.assert_allclose(np.reshape(info.k, (3, 3)), CameraModel(robot).K)
    assert (info.width, info.height) == (robot.camera.width, robot.camera.height)
    tf = msgs["/tf_static"]
    assert len(tf) == 1
    assert {t.child_frame_id for t in tf[0][2].transforms} == {"camera_optical_frame", "imu_link"}
    assert msgs["/cmd_vel"][-1][2].linear.x == pytest.approx(0.4, abs=0.15)
    plan = msgs["/plan"][0][2]
    assert plan.header.frame_id == "odom" and len(plan.poses) > 100
    names = {m.data for _, _, m in msgs["/terrain/ground_truth"]}
    assert names <= {"concrete", "grass"} and "concrete" in names

    sim_meta = meta["vinet_sim"]
    assert sim_meta["world"] == "transition" and sim_meta["seed"] == "4"
    assert sim_meta["terrains"] == ",".join(res.terrains)
    assert sim_meta["kind"] == "tracking" and sim_meta["driver"] == "track:line"


def test_rosbags_reads_every_topic_like_mcap(tracking_log):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path, res = tracking_log
    mcap_msgs, _, _ = _decode_mcap(path)
    got: dict[str, list] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == ALL_TOPICS
        for conn, t, raw in reader.messages():
            got.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    assert {t: len(v) for t, v in got.items()} == res.counts
    pwm_rb = np.array([[m.left, m.right] for _, m in got["/cmd_pwm"]])
    pwm_mc = np.array([[m.left, m.right] for _, _, m in mcap_msgs["/cmd_pwm"]])
    np.testing.assert_array_equal(pwm_rb, pwm_mc)
    assert [t for t, _ in got["/imu/data"]] == [t for t, _, _ in mcap_msgs["/imu/data"]]
    gyro_rb = np.array([[m.angular_velocity.x, m.angular_velocity.z] for _, m in got["/imu/data"]])
    gyro_mc = np.array(
        [[m.angular_velocity.x, m.angular_velocity.z] for _, _, m in mcap_msgs["/imu/data"]]
    )
    np.testing.assert_array_equal(gyro_rb, gyro_mc)
    jpeg = got["/camera/image/compressed"][3][1].data
    assert bytes(jpeg.tobytes()) == bytes(mcap_msgs["/camera/image/compressed"][3][2].data)
    assert got["/terrain/ground_truth"][0][1].data == mcap_msgs["/terrain/ground_truth"][0][2].data
    assert len(got["/plan"][0][1].poses) == len(mcap_msgs["/plan"][0][2].poses)


def test_same_seed_gives_the_same_messages_and_another_seed_does_not(tmp_path):
    kw = dict(duration_s=1.0, driver="wander")
    a = record("smooth_tiles", tmp_path / "a.mcap", seed=7, **kw)
    b = record("smooth_tiles", tmp_path / "b.mcap", seed=7, **kw)
    c = record("smooth_tiles", tmp_path / "c.mcap", seed=8, **kw)
    ma, mb, mc = (_raw_messages(r.path) for r in (a, b, c))
    assert len(ma) == sum(a.counts.values()) > 300
    assert ma == mb  # topics, times and every byte of every message (images included)
    diff = {t for (t, _, x), (_, _, y) in zip(ma, mc) if x != y}
    assert {"/imu/data", "/cmd_pwm", "/camera/image/compressed"} <= diff


def test_existing_log_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "x.mcap"
    out.write_bytes(b"precious")
    with pytest.raises(UserError, match="--force"):
        record("concrete", out, duration_s=0.5, camera=False)
    assert out.read_bytes() == b"precious"
    record("concrete", out, duration_s=0.5, camera=False, force=True)
    assert out.read_bytes()[:8] != b"precious" and len(_raw_messages(out)) > 50


class _Interrupt:
    """A progress callback that raises Ctrl-C once the log is half written."""

    def __init__(self, at: float):
        self.at, self.seen = at, []

    def __call__(self, t: float) -> None:
        self.seen.append(t)
        if t >= self.at:
            raise KeyboardInterrupt


def test_interrupted_record_leaves_no_file_and_keeps_the_old_one(tmp_path):
    out = tmp_path / "log.mcap"
    stop = _Interrupt(at=1.5)  # progress > duration/2 means messages are being written
    with pytest.raises(KeyboardInterrupt):
        record("concrete", out, duration_s=2.0, camera=True, progress=stop)
    assert max(stop.seen) >= 1.5
    assert list(tmp_path.iterdir()) == []  # neither the log nor a temporary
    # with --force over an existing log, an interrupted rerun keeps the old log intact
    record("concrete", out, duration_s=0.5, camera=False)
    before = out.read_bytes()
    with pytest.raises(KeyboardInterrupt):
        record("concrete", out, duration_s=2.0, force=True, progress=_Interrupt(at=1.5))
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["log.mcap"]


def test_excitation_log_without_camera_has_no_camera_topics(tmp_path):
    res = record(
        "mulch", tmp_path / "e.mcap", duration_s=3.0, driver="excite", camera=False, seed=1
    )
    msgs, meta, _ = _decode_mcap(res.path)
    assert set(msgs) == {"/cmd_pwm", "/imu/data", "/odom", "/tf_static", "/terrain/ground_truth"}
    assert meta["vinet_sim"]["kind"] == "excitation" and meta["vinet_sim"]["terrains"] == "mulch"
    assert len(msgs["/cmd_pwm"]) == 61


class _OwnTracker:
    """A user's driver (what the NMPC plugs in as): a fixed plan, cmd_vel and PWM."""

    def __init__(self):
        self.plan = np.array([[0.0, 0.0, 0.0], [1.0, 0.3, 0.0], [2.0, 0.6, 0.1]])  # t, x, y

    def reset(self, state):
        self.start = state

    def command(self, t, odom):
        from vinet_lightning.sim.drivers import Command

        return Command(pwm=(0.5, 0.55), cmd_vel=(0.3, 0.05), plan=self.plan)


def test_a_users_driver_plugs_into_record(tmp_path):
    res = record(
        "asphalt", tmp_path / "own.mcap", duration_s=1.0, driver=_OwnTracker(), camera=False
    )
    msgs, meta, _ = _decode_mcap(res.path)
    assert meta["vinet_sim"]["driver"] == "_OwnTracker" and meta["vinet_sim"]["kind"] == "tracking"
    assert len(msgs["/plan"]) == 1  # published when a new plan object appears
    poses = msgs["/plan"][0][2].poses
    assert [p.header.stamp.sec - START_NS // 10**9 for p in poses] == [0, 1, 2]
    assert {(m.linear.x, m.angular.z) for _, _, m in msgs["/cmd_vel"]} == {(0.3, 0.05)}
    assert {(round(m.left, 5), round(m.right, 5)) for _, _, m in msgs["/cmd_pwm"]} == {(0.5, 0.55)}


class _Broken(_OwnTracker):
    def command(self, t, odom):
        from vinet_lightning.sim.drivers import Command

        return Command(pwm=(float("nan"), 0.0)) if t > 0.5 else super().command(t, odom)


def test_a_driver_giving_nan_pwm_is_a_clear_error_and_writes_nothing(tmp_path):
    with pytest.raises(UserError, match=r"_Broken.command at t=0.550 s gave a non-finite PWM"):
        record("asphalt", tmp_path / "bad.mcap", duration_s=1.0, driver=_Broken(), camera=False)
    assert list(tmp_path.iterdir()) == []
