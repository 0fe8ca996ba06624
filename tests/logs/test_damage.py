"""The damage matrix: a damaged MCAP log loses only its damaged chunks, invents nothing, never
crashes, and reports each loss once (file, byte range, time range)."""

from __future__ import annotations

import re
import warnings
from collections import Counter

import pytest
from mcap_damage import NAMES, cases, chunk_flips, make_original, named

from vinet_lightning.logs.reader import LogWarning, read_log
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log


@pytest.fixture(scope="module")
def original(tmp_path_factory):
    return make_original(tmp_path_factory.mktemp("damage") / "orig.mcap")


def _kept(log) -> Counter:
    return Counter((topic, t, bytes(p)) for topic, msgs in log.raw.items() for t, p in msgs)


def _read(path):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        log = read_log(path)
    assert [str(w.message) for w in got if issubclass(w.category, LogWarning)] == log.warnings
    return log


def _ranges(text: str) -> list[tuple[int, int]]:
    return [(int(a), int(b)) for a, b in re.findall(r"bytes (\d+)-(\d+)", text)] + [
        (int(b), int(b) + 1) for b in re.findall(r"ends at byte (\d+)", text)
    ]


def test_the_fixture_has_many_chunks(original):
    from mcap.reader import make_reader

    assert len(original.chunks) >= 6 and all(original.per_chunk)
    with original.path.open("rb") as fh:
        n = make_reader(fh).get_summary().statistics.message_count
    assert sum(original.everything.values()) == n > 1000
    log = _read(original.path)
    assert not log.warnings and _kept(log) == original.everything


@pytest.mark.parametrize("name", ["flip_each_chunk", *NAMES])
def test_damage_matrix(original, name, tmp_path):
    todo = chunk_flips(original) if name == "flip_each_chunk" else [named(original, name)]
    assert set(NAMES) | {c.name for c in chunk_flips(original)} == {c.name for c in cases(original)}
    for c in todo:
        _check(original, c, tmp_path)


def _check(original, c, tmp_path):
    path = tmp_path / f"{c.name}.mcap"
    path.write_bytes(c.data)
    log = _read(path)  # never raises
    kept = _kept(log)
    assert not kept - original.everything, f"{c.name}: invented messages"
    need: Counter = Counter()
    for i, msgs in enumerate(original.per_chunk):
        if i not in c.damaged:
            need += msgs
    missing = need - kept
    assert not missing, f"{c.name}: lost {sum(missing.values())} messages of undamaged chunks"
    # every topic's times are in order, as in the original
    for topic, t in log.times.items():
        assert list(t) == sorted(t), topic
    # one report per damage, naming the file and a byte range that holds the damage
    assert len(log.warnings) == c.warnings, log.warnings
    for w in log.warnings:
        assert w.startswith(f"{path}: ")
    for spot in c.spots:
        holding = [w for w in log.warnings if any(a <= spot < b for a, b in _ranges(w))]
        cut = [w for w in log.warnings if spot == len(c.data) and re.search(r"\b(end|ends)\b", w)]
        assert len(holding) == 1 or len(cut) == 1, (c.name, spot, log.warnings)
    lost = [i for i in c.damaged if original.per_chunk[i] - kept]
    if lost and c.indexed:  # the chunk index gives the lost time range exactly
        t0 = min(original.chunks[i].message_start_time for i in lost) / 1e9
        t1 = max(original.chunks[i].message_end_time for i in lost) / 1e9
        assert any(f"from {t0:.3f} s to {t1:.3f} s" in w for w in log.warnings), log.warnings
    if lost and c.indexed and not c.name.startswith("trunc") and c.name != "zero_block":
        n = sum(sum(original.per_chunk[i].values()) for i in lost)
        assert any(f"holding {n} messages" in w for w in log.warnings), log.warnings


def test_late_channel_definitions_resolve_buffered_messages(original, tmp_path):
    """No summary and the chunk defining every channel lost: later chunks' messages wait for
    the channel records of the (truncated) summary section and are all kept."""
    c = named(original, "noindex_flip_chunk0")
    path = tmp_path / "late.mcap"
    path.write_bytes(c.data)
    log = _read(path)
    need = sum((m for m in original.per_chunk[1:]), Counter())
    assert _kept(log) == need
    assert "/imu/data" in log.types and len(log.messages["/imu/data"]) > 0


def test_definitions_never_found_are_dropped_and_reported_once(original, tmp_path):
    """Chunk 0 (where the channels are defined) damaged and the file cut inside chunk 5: the
    messages of chunks 1-4 on those channels cannot be decoded; they are dropped with one
    report, never guessed."""
    d = bytearray(original.data)
    c0, c5 = original.chunks[0], original.chunks[5]
    d[c0.chunk_start_offset + 300] ^= 0x10
    path = tmp_path / "orphans.mcap"
    path.write_bytes(bytes(d[: c5.chunk_start_offset + 500]))
    log = _read(path)
    assert not _kept(log) - original.everything
    orphan = [w for w in log.warnings if "definition was lost" in w]
    assert len(orphan) == 1 and re.search(r"\d+ messages on channel id\(s\) [\d, ]+", orphan[0])
    assert len(log.warnings) == 3  # chunk 0, the truncation, the orphans


def test_unchunked_and_uncompressed_logs_recover_too(tmp_path):
    """A log without chunk compression: a bit flip still loses only its chunk (by CRC)."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    src = write_synthetic_log(tmp_path / "a.mcap", SynthLog(duration_s=3.0), chunk_size=32 * 1024)
    out = tmp_path / "raw.mcap"
    with src.open("rb") as fh, out.open("wb") as oh:
        r = make_reader(fh)
        w = Writer(oh, chunk_size=32 * 1024, compression=CompressionType.NONE)
        w.start("ros2", "test")
        summary = r.get_summary()
        for s in summary.schemas.values():
            w.register_schema(s.name, s.encoding, s.data)
        for ch in summary.channels.values():
            w.register_channel(ch.topic, ch.message_encoding, ch.schema_id, ch.metadata)
        n = 0
        for _, ch, m in r.iter_messages(log_time_order=False):
            w.add_message(ch.id, m.log_time, m.data, m.publish_time, m.sequence)
            n += 1
        w.finish()
    with out.open("rb") as fh:
        chunks = sorted(
            make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset
        )
    assert {c.compression for c in chunks} == {""} and len(chunks) >= 3
    d = bytearray(out.read_bytes())
    mid = chunks[1]
    d[mid.chunk_start_offset + mid.chunk_length // 2] ^= 0x01
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(d))
    log = _read(bad)
    assert len(log.warnings) == 1 and "CRC mismatch" in log.warnings[0]
    kept = sum(len(v) for v in log.raw.values())
    assert 0 < kept < n


def test_random_damage_never_crashes_nor_invents(original, tmp_path):
    """300 random single-bit flips, zeroed runs and cuts anywhere in the file (magic bytes,
    headers, indexes, summary, footer): read_log never raises, never invents a message, and
    keeps every chunk that the damage does not touch."""
    import numpy as np

    rng = np.random.default_rng(9)
    d, everything = original.data, original.everything
    spans = [(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length) for c in original.chunks]
    path = tmp_path / "fuzz.mcap"
    for k in range(300):
        at = int(rng.integers(0, len(d)))
        kind = k % 3
        if kind == 0:
            b = bytearray(d)
            b[at] ^= 1 << int(rng.integers(0, 8))
            bad, hit = bytes(b), range(at, at + 1)
        elif kind == 1:
            n = int(rng.integers(1, 600))
            bad, hit = d[:at] + bytes(n) + d[at + n :], range(at, at + n)
            bad = bad[: len(d)]
        else:
            bad, hit = d[:at], range(at, len(d))
        path.write_bytes(bad)
        if at < 8 and kind != 0:
            continue  # no magic bytes left: not an MCAP file (a LogError, tested elsewhere)
        log = _read(path)
        kept = _kept(log)
        assert not kept - everything, (k, at)
        need = sum(
            (m for (a, b), m in zip(spans, original.per_chunk) if b <= hit.start or a >= hit.stop),
            Counter(),
        )
        if at >= 8:
            assert not need - kept, (k, kind, at, log.warnings)
