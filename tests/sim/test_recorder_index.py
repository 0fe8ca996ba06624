"""The recorder's chunking: configurable (conf/sim/recorder.yaml), the mcap library's default
chunk size by default, and the Foxglove-style index (summary, chunk and message indexes,
statistics) intact whatever the size."""

from __future__ import annotations

import dataclasses
import inspect
import io
import struct

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.recorder import RecorderSettings, load_recorder_settings, record
from vinet_lightning.sim.robot import load_robot


def _small_robot():
    r = load_robot()
    return dataclasses.replace(r, camera=dataclasses.replace(r.camera, width=192, height=108))


def test_default_chunk_size_is_the_mcap_librarys(tmp_path):
    s = load_recorder_settings()
    assert s.chunk_size is None
    assert s.writer_chunk_size() == inspect.signature(Writer).parameters["chunk_size"].default
    (tmp_path / "r.yaml").write_text("chunk_size: 65536\n")
    assert load_recorder_settings(tmp_path / "r.yaml").writer_chunk_size() == 65536
    (tmp_path / "bad.yaml").write_text("chunk_size: 10\n")
    with pytest.raises(ConfigError, match="chunk_size: must be at least 1024"):
        load_recorder_settings(tmp_path / "bad.yaml")
    (tmp_path / "typo.yaml").write_text("chunksize: 65536\n")
    with pytest.raises(ConfigError, match="unknown field"):
        load_recorder_settings(tmp_path / "typo.yaml")


def test_small_chunks_keep_the_index_foxglove_reads(tmp_path):
    out = tmp_path / "small.mcap"
    res = record(
        "transition",
        out,
        duration_s=3.0,
        seed=2,
        driver="track:line",
        robot=_small_robot(),
        settings=RecorderSettings(chunk_size=64 * 1024),
    )
    data = out.read_bytes()
    with out.open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        everything = [(c.topic, m.log_time) for _, c, m in reader.iter_messages()]
        t_mid = (summary.statistics.message_start_time + summary.statistics.message_end_time) // 2
        late = [(c.topic, m.log_time) for _, c, m in reader.iter_messages(starting_at=t_mid)]
        imu = [m.log_time for _, _, m in reader.iter_messages(topics=["/imu/data"])]
        meta = {m.name for m in reader.iter_metadata()}
    chunks = summary.chunk_indexes
    assert len(chunks) >= 4 and {c.compression for c in chunks} == {"zstd"}
    assert all(c.uncompressed_size <= 64 * 1024 + 200_000 for c in chunks)  # one frame over
    stats = summary.statistics
    assert stats.message_count == len(everything) == sum(res.counts.values())
    assert stats.chunk_count == len(chunks) and stats.channel_count == len(res.counts)
    by_id = {c.id: c.topic for c in summary.channels.values()}
    assert {by_id[k]: v for k, v in stats.channel_message_counts.items()} == res.counts
    assert late == [x for x in everything if x[1] >= t_mid]  # a seek through the chunk index
    assert len(imu) == res.counts["/imu/data"] and "vinet_sim" in meta
    assert summary.metadata_indexes and summary.schemas and summary.channels
    # each chunk's message index records: one per channel in it, one entry per message
    total = 0
    for c in chunks:
        at = min(c.message_index_offsets.values())
        block = data[at : at + c.message_index_length]
        pos = 0
        while pos < len(block):
            op, length, _, n_bytes = struct.unpack_from("<BQHI", block, pos)
            assert op == 0x07 and n_bytes == length - 6
            total += n_bytes // 16
            pos += 9 + length
    assert total == stats.message_count


def test_rosbags_reads_a_small_chunk_log(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out = tmp_path / "s.mcap"
    res = record(
        "smooth_tiles",
        out,
        duration_s=1.0,
        seed=1,
        robot=_small_robot(),
        settings=RecorderSettings(chunk_size=16 * 1024),
    )
    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as rb:
        n = sum(1 for conn, _, raw in rb.messages() if rb.deserialize(raw, conn.msgtype))
    assert n == sum(res.counts.values())
    with out.open("rb") as fh:
        assert len(make_reader(io.BytesIO(fh.read())).get_summary().chunk_indexes) >= 3
