"""Patches and IMU windows: geometry on exact synthetic ground, pairing modes, other robots' logs."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from vinet_lightning.preprocess.samples import process_log
from vinet_lightning.testing.synthetic_logs import COLOURS, SynthLog, write_synthetic_log

T0 = 1000.0
STRIPES = [(-1e9, "concrete"), (2.0, "grass")]  # grass from x = 2 m on


@pytest.fixture(scope="module")
def striped(tmp_path_factory):
    p = tmp_path_factory.mktemp("striped") / "striped.mcap"
    return write_synthetic_log(p, SynthLog(duration_s=10.0, v=0.4, stripes=STRIPES, camera_hz=5.0))


def _mean_rgb(s, i):
    return s.images[s.index["img"][i]].reshape(3, -1).mean(1)


def test_patch_shows_the_ground_ahead_and_window_is_where_robot_drives_on_it(striped, prep):
    s = process_log(striped, prep)
    assert s.images.shape[1:] == (3, 128, 128) and s.imu.shape[1:] == (60, 8)
    assert len(s.index) >= 20 and s.dropped.get("mixed_terrain", 0) > 0
    x_frame = 0.4 * (s.index["t"] - T0)  # robot position when the frame was taken
    x_pair = 0.4 * (s.index["t_pair"] - T0)  # ... and when the IMU window is centred
    for i in range(len(s.index)):
        assert np.abs(_mean_rgb(s, i) - COLOURS[s.index["terrain"][i]]).max() < 12
    # the window is centred where the robot crosses the patch centre (0.6..1.0 m ahead)
    ahead = x_pair - x_frame
    assert np.all((ahead > 0.55) & (ahead < 1.05)) and np.all(s.index["dist"] < 0.05)
    # frames taken on concrete that see grass are labelled grass: the label follows the patch
    early = (s.index["terrain"] == "grass") & (x_frame < 2.0)
    assert early.any()
    # the whole window lies on the patch's terrain
    half = 29.5 / 30 * 0.4
    lab_grass = s.index["terrain"] == "grass"
    assert np.all(x_pair[lab_grass] - half >= 2.0) and np.all(x_pair[~lab_grass] + half < 2.0)


def test_same_time_pairing_ends_window_at_the_frame(striped, prep):
    s = process_log(striped, prep.replace(pairing={"mode": "same_time"}))
    assert len(s.index) > 0
    assert np.allclose(s.index["t_pair"], s.index["t"])  # window ends at the frame's time
    # labels are where the robot is, so some patches (grass ahead) are labelled concrete: the
    # run-time view, not a training pair
    x_frame = 0.4 * (s.index["t"] - T0)
    assert np.all((s.index["terrain"] == "grass") == (x_frame >= 2.0))


def test_imu_window_values_follow_the_log(striped, prep):
    """Synthetic a_z carries stripe-specific vibration and PWM = v; check units and order."""
    s = process_log(striped, prep)
    w = s.imu
    assert np.allclose(w[:, :, 6], 0.4, atol=1e-6) and np.allclose(w[:, :, 7], 0.4, atol=1e-6)
    assert np.allclose(w[:, :, 2].mean(), 9.81, atol=0.05)  # base_link z up, gravity reaction
    assert s.index["has_pwm"].all()


@pytest.mark.parametrize("encoding", ["rgb8", "bgr8", "mono8"])
def test_other_robot_rosbags_log_reads_through_topic_map(tmp_path, prep, encoding):
    """rosbags-written rosbag2 (mcap storage), other topic names, IMU at 100 Hz, raw images."""
    names = {
        "image": "/front_cam/image_raw",
        "camera_info": "/front_cam/camera_info",
        "imu": "/mti/imu",
        "odom": "/wheel/odometry",
        "pwm": "/motors/pwm",
        "terrain": "/labels/terrain",
        "tf_static": "/tf_static",
    }
    cfg = SynthLog(
        duration_s=8.0,
        v=0.4,
        stripes=STRIPES,
        camera_hz=5.0,
        imu_hz=100.0,
        raw_image=encoding,
        topics=names,
    )
    bag = write_synthetic_log(tmp_path / "robot_bag", cfg, writer="rosbags", storage="mcap")
    tmap = tmp_path / "acme.yaml"
    tmap.write_text(
        yaml.safe_dump(
            {"name": "acme", "time_base": "header", "plan": None, "cmd_vel": None, **names}
        )
    )
    s = process_log(bag, prep.replace(topics=str(tmap)))
    assert s.info["kind"] == "rosbag2" and len(s.index) >= 10
    for i in range(len(s.index)):
        want = np.array(COLOURS[s.index["terrain"][i]], float)
        if encoding == "mono8":
            want = np.full(3, want @ [0.299, 0.587, 0.114])
        assert np.abs(_mean_rgb(s, i) - want).max() < 12
    # same samples as the 200 Hz log in our own naming: IMU resampled to the same 30 Hz grid
    ref = process_log(
        write_synthetic_log(
            tmp_path / "ref.mcap", SynthLog(duration_s=8.0, v=0.4, stripes=STRIPES, camera_hz=5.0)
        ),
        prep,
    )
    common, a, b = np.intersect1d(
        np.round(s.index["t"], 3), np.round(ref.index["t"], 3), return_indices=True
    )
    assert len(common) >= 0.8 * len(ref.index)
    assert np.allclose(s.imu[a][:, :, 6:], ref.imu[b][:, :, 6:], atol=1e-6)
    assert np.abs(s.imu[a][:, :, 2].mean(1) - ref.imu[b][:, :, 2].mean(1)).max() < 0.05


def test_imu_only_log_gives_imu_only_samples(tmp_path, prep):
    p = write_synthetic_log(
        tmp_path / "nocam.mcap", SynthLog(duration_s=8.0, camera=False, stripes=[(-1e9, "soil")])
    )
    s = process_log(p, prep.replace(labels={"sidecar": None}))
    # no camera, no ground-truth messages (they come with frames): labelled by a sidecar instead
    assert len(s.index) == 0 and s.dropped["no_terrain_label"] > 0
    side = tmp_path / "labels.yaml"
    side.write_text(yaml.safe_dump({"logs": [{"log": "nocam*", "terrain": "soil"}]}))
    s = process_log(p, prep.replace(labels={"sidecar": str(side)}))
    assert s.info["imu_only"] and s.info["label_source"] == "sidecar"
    assert len(s.index) > 0 and (s.index["img"] == -1).all() and s.images.shape[0] == 0
    assert (s.index["terrain"] == "soil").all()


def test_sidecar_time_ranges_csv(tmp_path, prep):
    p = write_synthetic_log(
        tmp_path / "run7.mcap", SynthLog(duration_s=10.0, topics={"terrain": "/x"})
    )
    side = tmp_path / "labels.csv"
    side.write_text("log,start_s,end_s,terrain\nrun7.mcap,0,5,concrete\nrun7.mcap,5,,grass\n")
    s = process_log(p, prep.replace(labels={"sidecar": str(side)}))
    assert set(s.index["terrain"]) == {"concrete", "grass"}
    c = s.index["terrain"] == "concrete"
    half = 29.5 / 30
    assert np.all(s.index["t_pair"][c] + half < T0 + 5) and np.all(
        s.index["t_pair"][~c] - half >= T0 + 5
    )


def test_sidecar_overlapping_ranges_rejected(tmp_path):
    from vinet_lightning.errors import ConfigError
    from vinet_lightning.logs.semantic import load_sidecar

    side = tmp_path / "labels.csv"
    side.write_text("log,start_s,end_s,terrain\nrun7,0,6,concrete\nrun7,5,,grass\n")
    with pytest.raises(ConfigError, match=r"labels\.csv: log 'run7': time ranges overlap"):
        load_sidecar(side)
