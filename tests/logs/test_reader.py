"""Reading logs: bare MCAP, rosbag2 directories, and damaged files (truncated, corrupt chunk)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from vinet_lightning.errors import LogError
from vinet_lightning.logs.reader import LogWarning, find_logs, read_log
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log


@pytest.fixture(scope="module")
def good_log(tmp_path_factory):
    p = tmp_path_factory.mktemp("reader") / "good.mcap"
    return write_synthetic_log(p, SynthLog(duration_s=4.0, camera_hz=5.0), chunk_size=64 * 1024)


def _chunks(path):
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return list(make_reader(fh).get_summary().chunk_indexes)


def test_good_log_reads_all_topics_with_footer(good_log):
    with __import__("warnings").catch_warnings():
        __import__("warnings").simplefilter("error", LogWarning)
        log = read_log(good_log)
    assert log.kind == "mcap" and not log.warnings
    assert len(log.messages["/odom"]) == 200 and len(log.messages["/imu/data"]) == 800
    assert log.types["/camera/image/compressed"] == "sensor_msgs/msg/CompressedImage"
    assert np.all(np.diff(log.times["/imu/data"]) > 0)


def test_truncated_mcap_recovers_prefix_and_warns(good_log, tmp_path):
    data = good_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])  # recorder killed: no summary, no footer
    with pytest.warns(LogWarning, match=r"cut\.mcap.*(truncated|no footer).*recovered"):
        log = read_log(cut)
    full = read_log(good_log)
    n = len(log.messages["/odom"])
    assert 0 < n < len(full.messages["/odom"])
    # what was recovered is exactly the beginning of the log
    assert [t for t, _ in log.messages["/odom"]] == [t for t, _ in full.messages["/odom"][:n]]
    assert re.search(r"last log time \d+\.\d+ s|no footer after \d+ messages", log.warnings[0])


def test_corrupt_chunk_is_skipped_naming_its_time_range(good_log, tmp_path):
    chunks = _chunks(good_log)
    assert len(chunks) >= 3
    mid = chunks[len(chunks) // 2]
    data = bytearray(good_log.read_bytes())
    # scribble over the middle of the chunk's compressed records
    a = mid.chunk_start_offset + mid.chunk_length // 2
    data[a : a + 64] = bytes(64)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.warns(
        LogWarning, match=r"bad\.mcap: corrupt chunk .* from \d+\.\d+ s to \d+\.\d+ s: skipped"
    ):
        log = read_log(bad)
    t = log.times["/imu/data"]
    full = read_log(good_log).times["/imu/data"]
    missing = np.setdiff1d(full, t)
    # the messages of that chunk are missing, those before and after are there
    assert len(missing) > 0 and len(t) + len(missing) == len(full)
    assert missing.min() >= mid.message_start_time and missing.max() <= mid.message_end_time
    assert t.min() < mid.message_start_time and t.max() > mid.message_end_time


def test_not_an_mcap_file(tmp_path):
    p = tmp_path / "x.mcap"
    p.write_bytes(b"hello world, not mcap")
    with pytest.raises(LogError, match=r"x\.mcap: not an MCAP file"):
        read_log(p)


def test_unsupported_encoding_names_topic(tmp_path):
    from mcap.writer import Writer

    p = tmp_path / "json.mcap"
    with p.open("wb") as fh:
        w = Writer(fh)
        w.start()
        sid = w.register_schema("nav_msgs/msg/Odometry", "jsonschema", b"{}")
        cid = w.register_channel("/odom", "json", sid)
        w.add_message(cid, log_time=10, data=b"{}", publish_time=10)
        w.finish()
    with pytest.raises(LogError, match=r"json\.mcap: topic /odom: unsupported encoding 'json'"):
        read_log(p, {"/odom"})


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_rosbag2_directory(tmp_path, storage):
    bag = write_synthetic_log(
        tmp_path / f"bag_{storage}", SynthLog(duration_s=2.0), writer="rosbags", storage=storage
    )
    assert (bag / "metadata.yaml").is_file()
    log = read_log(bag)
    assert log.kind == "rosbag2"
    assert len(log.messages["/odom"]) == 100
    assert log.types["/cmd_pwm"] == "vinet_msgs/msg/TrackPwm"
    assert find_logs(tmp_path) == [bag.resolve()]


def test_rosbag2_missing_listed_file(tmp_path):
    bag = write_synthetic_log(tmp_path / "bag", SynthLog(duration_s=1.0), writer="rosbags")
    next(bag.glob("*.mcap")).unlink()
    with pytest.raises(LogError, match=r"no such file \(listed in the rosbag2 metadata\)"):
        read_log(bag)


def test_find_logs_paths_globs_folders(tmp_path, good_log):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "one.mcap").write_bytes(good_log.read_bytes())
    (tmp_path / "a" / "sub").mkdir()
    (tmp_path / "a" / "sub" / "two.mcap").write_bytes(good_log.read_bytes())
    assert [p.name for p in find_logs(tmp_path / "a")] == ["one.mcap", "two.mcap"]
    assert [p.name for p in find_logs(str(tmp_path / "a" / "*.mcap"))] == ["one.mcap"]
    with pytest.raises(LogError, match=r"nothing\*\.mcap: no logs found"):
        find_logs(str(tmp_path / "nothing*.mcap"))


def test_rosbag2_file_compression_zstd(tmp_path):
    """`ros2 bag record -s mcap --compression-mode file --compression-format zstd`."""
    import yaml
    import zstandard

    bag = write_synthetic_log(tmp_path / "zbag", SynthLog(duration_s=2.0), writer="rosbags")
    (f,) = bag.glob("*.mcap")
    z = f.with_name(f.name + ".zstd")
    z.write_bytes(zstandard.ZstdCompressor().compress(f.read_bytes()))
    f.unlink()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info.update(compression_mode="FILE", compression_format="zstd", relative_file_paths=[z.name])
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    log = read_log(bag)
    assert len(log.messages["/odom"]) == 100 and not log.warnings
    info["compression_mode"] = "MESSAGE"
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(LogError, match=r"compression_mode MESSAGE .* not supported"):
        read_log(bag)
