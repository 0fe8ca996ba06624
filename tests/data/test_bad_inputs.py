"""Bad input -> one clear error or a counted skip, each naming file, topic and time."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from vinet_lightning.errors import ConfigError, LogError
from vinet_lightning.logs.streams import load_streams
from vinet_lightning.preprocess.samples import process_log
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

T0 = 1000.0  # SynthLog.start_ns in seconds


def _log(tmp_path, name="log.mcap", **kw):
    kw.setdefault("duration_s", 8.0)
    kw.setdefault("camera_hz", 5.0)
    return write_synthetic_log(tmp_path / name, SynthLog(**kw))


def test_missing_required_topic(tmp_path, prep):
    p = _log(tmp_path, topics={"odom": "/wheel_odom"})
    with pytest.raises(
        LogError,
        match=r"log\.mcap: required topic '/odom' \(odom\) has no messages; "
        r"topics in the log: .*/wheel_odom",
    ):
        process_log(p, prep)


def test_unknown_message_type(tmp_path, prep):
    p = _log(tmp_path)
    with pytest.raises(
        LogError,
        match=r"log\.mcap: topic /terrain/ground_truth \(imu\) has message type "
        r"'std_msgs/msg/String'; expected sensor_msgs/msg/Imu",
    ):
        load_streams(p, {"imu": "/terrain/ground_truth"}, require=("imu",))


def test_unknown_schema_on_a_mapped_topic(tmp_path, prep):
    """A message type we have never heard of on the IMU topic: named, with what was expected."""
    from mcap_ros2.writer import Writer

    p = tmp_path / "weird.mcap"
    with p.open("wb") as fh:
        w = Writer(fh)
        sid = w.register_msgdef("acme_msgs/msg/Shake", "float64 level")
        w.write_message("/imu/data", sid, {"level": 1.0}, log_time=5, publish_time=5)
        w.finish()
    with pytest.raises(
        LogError,
        match=r"weird\.mcap: topic /imu/data \(imu\) has message type "
        r"'acme_msgs/msg/Shake'",
    ):
        process_log(p, prep)


def test_timestamps_going_backwards_are_dropped_and_named(tmp_path, prep, quiet):
    p = _log(tmp_path, imu_backwards_at_s=3.0)
    st = load_streams(p)
    w = [x for x in st.warnings if "backwards" in x]
    assert w and "log.mcap: topic /imu/data: time goes backwards or repeats at t=1002.5" in w[0]
    assert np.all(np.diff(st.imu[:, 0]) > 0)
    s = process_log(p, prep)
    assert len(s.index) > 0 and any("backwards" in x for x in s.warnings)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_nan_or_inf_in_imu(tmp_path, prep, quiet, bad):
    p = _log(tmp_path, imu_nan_at_s=3.0, imu_bad_value=bad)
    st = load_streams(p)
    assert np.isfinite(st.imu).all()
    assert any(
        "topic /imu/data: 1 message(s) with NaN/inf dropped (first at t=1003.000 s)" in x
        for x in st.warnings
    )
    s = process_log(p, prep)
    assert len(s.index) > 0 and np.isfinite(s.imu).all()


def test_imu_gap_drops_windows_across_it(tmp_path, prep, quiet):
    gap = (4.0, 4.6)  # 0.6 s without IMU, bound 0.1 s
    p = _log(tmp_path, duration_s=10.0, imu_gap_s=gap)
    s = process_log(p, prep)
    assert s.dropped.get("imu_gap", 0) > 0
    assert "log.mcap: topic /imu/data at t=" in s.examples["imu_gap"]
    half = (prep.window - 1) / 2 / prep.imu_rate_hz
    lo, hi = s.index["t_pair"] - half - T0, s.index["t_pair"] + half - T0
    assert len(s.index) > 0
    # no kept window overlaps the gap; nothing was filled in
    assert np.all((hi < gap[0]) | (lo > gap[1]))
    clean = process_log(_log(tmp_path, "clean.mcap", duration_s=10.0), prep)
    assert len(clean.index) > len(s.index) and "imu_gap" not in clean.dropped


def test_missing_camera_info(tmp_path, prep):
    p = _log(tmp_path, camera_info=False)
    with pytest.raises(
        LogError,
        match=r"log\.mcap: topic /camera/camera_info \(camera info\) has no "
        r"messages but /camera/image/compressed has 40 frames",
    ):
        process_log(p, prep)
    # the documented remedy: intrinsics in the topic map
    cfg = SynthLog()
    k = [cfg.fx, 0, (cfg.width - 1) / 2, 0, cfg.fx, (cfg.height - 1) / 2, 0, 0, 1]
    tm = tmp_path / "myrobot.yaml"
    tm.write_text(
        yaml.safe_dump({"camera_intrinsics": {"width": cfg.width, "height": cfg.height, "k": k}})
    )
    s = process_log(p, prep.replace(topics=str(tm)))
    assert len(s.index) > 0


def test_missing_camera_extrinsics(tmp_path, prep, quiet):
    p = _log(tmp_path, tf_static=False)
    with pytest.raises(
        LogError,
        match=r"log\.mcap: no transform base_link -> camera_optical_frame in "
        r"/tf_static .*set camera_extrinsics in the topic map",
    ):
        process_log(p, prep)


def test_no_terrain_label_is_a_counted_skip(tmp_path, prep):
    p = _log(tmp_path, topics={"terrain": "/elsewhere"})
    s = process_log(p, prep)
    assert len(s.index) == 0 and s.dropped["no_terrain_label"] > 0
    assert s.examples["no_terrain_label"].startswith(f"{p}: topic /terrain/ground_truth at t=")


def test_standing_still_frames_dropped(tmp_path, prep):
    s = process_log(_log(tmp_path, duration_s=10.0, stop_after_s=5.0), prep)
    assert s.dropped["standing_still"] >= 20  # 5 s at 5 Hz
    assert np.all(s.index["t"] - T0 < 5.0) and np.all(s.index["speed"] > prep.patch.min_speed)


def test_terrain_without_navigation_label(tmp_path, synth_dataset, synth_cache):
    from vinet_lightning.data.datamodule import VINetDataModule

    table = tmp_path / "partial.yaml"
    doc = yaml.safe_load(open("conf/labels/paper.yaml"))
    del doc["labels"]["asphalt"]
    table.write_text(yaml.safe_dump(doc))
    dm = VINetDataModule(
        str(synth_dataset), split="cls5", label_table=str(table), cache_dir=synth_cache, block_s=4.0
    )
    with pytest.raises(
        ConfigError,
        match=r"no navigation label for terrain 'asphalt' \(first sample: "
        r".*asphalt\.mcap at t=\d+\.\d+ s\); add it under `labels:`",
    ):
        dm.setup("fit")


def test_bad_config_values_are_named(tmp_path):
    from vinet_lightning.preprocess.settings import load_prep_config

    with pytest.raises(ConfigError, match=r"pairing\.mode: 'closest'"):
        load_prep_config(pairing={"mode": "closest"})
    with pytest.raises(ConfigError, match=r"topic map 'nosuchrobot'.*available: .*default"):
        load_prep_config(topics="nosuchrobot").fingerprint()
