"""`python -m vinet_lightning.data repair LOG OUT`: every damaged copy of the damage matrix, and
the partial file of a killed `sim record`, become logs that `mcap`'s own indexed reader and
`rosbags` read without error, holding exactly what the reader recovers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings
from collections import Counter

import pytest
from mcap_damage import NAMES, chunk_flips, make_original, named

from vinet_lightning.data.__main__ import main
from vinet_lightning.logs.reader import read_log
from vinet_lightning.logs.repair import repair_log
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log


@pytest.fixture(scope="module")
def original(tmp_path_factory):
    return make_original(tmp_path_factory.mktemp("repair") / "orig.mcap")


def _quiet_read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_log(path)


def _kept(log) -> Counter:
    return Counter((topic, t, bytes(p)) for topic, msgs in log.raw.items() for t, p in msgs)


def check_indexed(path) -> Counter:
    """Read ``path`` as Foxglove-style indexed readers do; return its messages."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        got = Counter()
        for _, channel, message, _ in reader.iter_decoded_messages(log_time_order=True):
            got[(channel.topic, message.log_time, bytes(message.data))] += 1
        stats = summary.statistics
        assert stats.message_count == sum(got.values())
        if stats.message_count:
            assert summary.chunk_indexes and stats.chunk_count == len(summary.chunk_indexes)
            assert all(c.message_index_offsets for c in summary.chunk_indexes)
            # a seeking, time-window read through the chunk index
            t_mid = (stats.message_start_time + stats.message_end_time) // 2
            window = sum(1 for _ in reader.iter_messages(starting_at=t_mid))
            assert window == sum(n for (_, t, _), n in got.items() if t >= t_mid)
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as rb:
        n = 0
        for conn, _, raw in rb.messages():
            rb.deserialize(raw, conn.msgtype)
            n += 1
    assert n == sum(got.values())
    return got


@pytest.mark.parametrize("name", ["flip_each_chunk", *NAMES])
def test_repair_each_damage_case(original, name, tmp_path):
    todo = chunk_flips(original) if name == "flip_each_chunk" else [named(original, name)]
    for c in todo:
        _check_repair(c, tmp_path)


def _check_repair(c, tmp_path):
    bad = tmp_path / f"{c.name}.mcap"
    bad.write_bytes(c.data)
    out = tmp_path / f"{c.name}_fixed.mcap"
    res = repair_log(bad, out)
    recovered = _kept(_quiet_read(bad))
    assert res.messages == sum(recovered.values())
    assert len(res.lost) == c.warnings
    assert check_indexed(out) == recovered
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = read_log(out)  # a clean log now: no warning at all
    assert _kept(again) == recovered


def test_repair_keeps_metadata_schemas_and_an_intact_log_whole(tmp_path):
    src = write_synthetic_log(
        tmp_path / "m.mcap",
        SynthLog(duration_s=2.0),
        metadata={"vinet_sim": {"world": "x", "seed": "3"}},
    )
    out = tmp_path / "same.mcap"
    res = repair_log(src, out)
    assert res.intact and res.metadata == 1 and res.schemas == res.channels == 7
    log = read_log(out)
    assert log.metadata == {"vinet_sim": {"world": "x", "seed": "3"}}
    assert _kept(log) == _kept(read_log(src))
    assert log.types == read_log(src).types


def test_repair_cli_reports_losses_and_refuses_to_overwrite(original, tmp_path, capsys):
    c = chunk_flips(original)[3]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(c.data)
    out = tmp_path / "out.mcap"
    assert main(["repair", str(bad), str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "lost: corrupt chunk (ValueError: CRC mismatch) at bytes" in text
    n = sum(sum(m.values()) for i, m in enumerate(original.per_chunk) if i != 3)
    assert f"wrote {out}: {n} messages on 7 channels" in text and "1 loss above" in text
    before = out.read_bytes()
    with pytest.raises(SystemExit) as exc:
        main(["repair", str(bad), str(out), "--quiet"])
    assert exc.value.code == 2 and "exists; pass --force" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert main(["repair", str(original.path), str(out), "--quiet", "--force"]) == 0
    assert "nothing lost: the log was intact" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["repair", str(out), str(out), "--force", "--quiet"])
    assert "must differ" in capsys.readouterr().err


def test_repair_of_a_non_mcap_file_leaves_no_output(tmp_path, capsys):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all" * 10)
    out = tmp_path / "out.mcap"
    with pytest.raises(SystemExit) as exc:
        main(["repair", str(junk), str(out), "--quiet"])
    assert exc.value.code == 2 and "not an MCAP file" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [junk]  # no OUT, no temporary


@pytest.mark.skipif(os.name != "posix", reason="signals")
def test_repair_the_partial_file_of_a_killed_recorder(tmp_path, capsys):
    """SIGKILL `sim record` once two chunks are on disk: it leaves a hidden temporary without
    summary or footer; `data repair` turns it into a clean, indexed log."""
    from vinet_lightning.sim.recorder import load_recorder_settings

    two_chunks = 2.5 * load_recorder_settings().writer_chunk_size()
    out = tmp_path / "long.mcap"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vinet_lightning.sim",
            "record",
            "--world",
            "concrete",
            "--duration",
            "60",
            "--out",
            str(out),
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 120
    try:
        while True:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the recorder never wrote two chunks"
            tmp = list(tmp_path.glob(".long.mcap.tmp-*"))
            if tmp and tmp[0].stat().st_size > two_chunks:
                break
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=60)
    (partial,) = list(tmp_path.glob(".long.mcap.tmp-*"))
    assert not out.exists()
    fixed = tmp_path / "fixed.mcap"
    assert main(["repair", str(partial), str(fixed), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "lost: truncated" in text or "lost: no footer" in text
    recovered = _kept(_quiet_read(partial))
    got = check_indexed(fixed)
    assert got == recovered and sum(got.values()) > 1000
    log = read_log(fixed)
    assert len(log.messages["/camera/image/compressed"]) >= 20
    assert log.metadata["vinet_sim"]["world"].endswith("concrete")
