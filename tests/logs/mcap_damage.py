"""The damage matrix shared by test_damage.py and test_repair.py: a multi-chunk MCAP log and
damaged copies of it, each with the chunks it damages (ground truth from the ``mcap`` library's
own chunk parser, not from the code under test)."""

from __future__ import annotations

import io
import struct
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log


@dataclass
class Original:
    path: Path
    data: bytes
    chunks: list  # ChunkIndex records by offset
    per_chunk: list[Counter]  # (topic, log time, payload) of each chunk's messages
    summary_start: int
    footer_at: int
    channels_end: int  # file offset just after the summary's last Channel record

    @property
    def everything(self) -> Counter:
        total: Counter = Counter()
        for c in self.per_chunk:
            total += c
        return total


@dataclass
class Case:
    name: str
    data: bytes
    damaged: set[int]  # indices of the chunks whose messages may be lost
    spots: list[int]  # damaged byte offsets (a truncation: the new file size)
    warnings: int = 1  # one per independent damage
    indexed: bool = True  # footer and summary intact: loss times come from the chunk index
    extra: set[str] = field(default_factory=set)


def make_original(path: Path) -> Original:
    """A 6 s synthetic log (camera, IMU, odometry, ...) in about eight zstd chunks."""
    from mcap.data_stream import ReadDataStream
    from mcap.reader import make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk

    write_synthetic_log(path, SynthLog(duration_s=6.0, camera_hz=5.0), chunk_size=96 * 1024)
    data = path.read_bytes()
    with path.open("rb") as fh:
        summary = make_reader(fh).get_summary()
    topics = {c.id: c.topic for c in summary.channels.values()}
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    per_chunk = []
    for c in chunks:
        a = c.chunk_start_offset
        rec = Chunk.read(ReadDataStream(io.BytesIO(data[a + 9 : a + c.chunk_length])))
        per_chunk.append(
            Counter(
                (topics[r.channel_id], r.log_time, bytes(r.data))
                for r in breakup_chunk(rec, validate_crc=True)
                if isinstance(r, Message)
            )
        )
    footer_at = len(data) - 8 - 29
    (summary_start,) = struct.unpack_from("<Q", data, footer_at + 9)
    pos = channels_end = summary_start
    while pos < footer_at:
        op, length = struct.unpack_from("<BQ", data, pos)
        pos += 9 + length
        if op == 0x04:
            channels_end = pos
    return Original(path, data, chunks, per_chunk, summary_start, footer_at, channels_end)


def _flip(data: bytes, offset: int, bit: int = 3) -> bytes:
    b = bytearray(data)
    b[offset] ^= 1 << bit
    return bytes(b)


def _zero(data: bytes, offset: int, n: int = 4096) -> bytes:
    b = bytearray(data)
    b[offset : offset + n] = bytes(min(n, len(b) - offset))
    return bytes(b)


NAMES = [  # the cases besides one bit flip in each chunk (chunk_flips)
    "flip_header_opcode",
    "flip_header_length",
    "flip_header_crc",
    "flip_header_compression",
    "flip_header_time",
    "flip_summary",
    "flip_summary_schema",
    "flip_footer",
    "flip_footer_crc",
    "zero_block",
    "zero_block_first",
    "trunc_in_chunk",
    "trunc_in_first_chunk",
    "trunc_in_summary",
    "trunc_after_data_end",
    "noindex_flip_chunk0",
    "noindex_flip_header_length",
    "noindex_flip_header_opcode",
    "noindex_zero_block",
]


def chunk_flips(o: Original) -> list[Case]:
    """One bit flip inside the compressed records of each chunk."""
    return [c for c in cases(o) if c.name.startswith("flip_chunk")]


def named(o: Original, name: str) -> Case:
    """The case called ``name`` (one of NAMES)."""
    return {c.name: c for c in cases(o)}[name]


def cases(o: Original) -> list[Case]:
    """Bit flips in each chunk, in chunk headers, summary and footer; zeroed blocks;
    truncations inside a chunk, inside the summary and after the data end; and the same
    damage without a usable summary (cut inside it, after its channel records)."""
    d, ch = o.data, o.chunks
    n = len(ch)
    start = [c.chunk_start_offset for c in ch]
    end = [c.chunk_start_offset + c.chunk_length for c in ch]
    out = []
    for i in range(n):
        at = start[i] + int(ch[i].chunk_length * 0.6)
        out.append(Case(f"flip_chunk{i}", _flip(d, at), {i}, [at]))
    h = start[1]
    out += [
        Case("flip_header_opcode", _flip(d, h, 0), {1}, [h]),  # chunk -> message index
        Case("flip_header_length", _flip(d, h + 8, 6), {1}, [h + 8]),
        Case("flip_header_crc", _flip(d, h + 9 + 24), {1}, [h + 9 + 24]),
        Case("flip_header_compression", _flip(d, h + 9 + 36), {1}, [h + 9 + 36]),
        # the chunk's start time is covered by no CRC, but no message is damaged either
        Case("flip_header_time", _flip(d, h + 9 + 2), set(), [], warnings=0),
    ]
    mid_summary = (o.summary_start + o.footer_at) // 2
    out += [
        Case("flip_summary", _flip(d, mid_summary), set(), [mid_summary]),
        Case("flip_summary_schema", _flip(d, o.summary_start + 40), set(), [o.summary_start + 40]),
        Case("flip_footer", _flip(d, o.footer_at + 9 + 1), set(), [o.footer_at + 10]),
        Case("flip_footer_crc", _flip(d, o.footer_at + 9 + 17), set(), [o.footer_at + 26]),
        # 8 KiB of zeros over the end of chunk 2, its message index and the head of chunk 3
        Case("zero_block", _zero(d, end[2] - 2048, 8192), {2, 3}, [end[2] - 2048]),
        Case("zero_block_first", _zero(d, start[0]), {0}, [start[0]]),
        Case(
            "trunc_in_chunk",
            d[: start[n // 2] + ch[n // 2].chunk_length // 2],
            set(range(n // 2, n)),
            [start[n // 2] + ch[n // 2].chunk_length // 2],
            indexed=False,
        ),
        Case(
            "trunc_in_first_chunk",
            d[: start[0] + 100],
            set(range(n)),
            [start[0] + 100],
            indexed=False,
        ),
        Case("trunc_in_summary", d[:mid_summary], set(), [mid_summary], indexed=False),
        Case("trunc_after_data_end", d[: o.summary_start], set(), [o.summary_start], indexed=False),
    ]
    # no usable summary: each damage below plus the cut at channels_end (a second report)
    cut = o.channels_end
    for name, damaged, spot, bad in [
        ("flip_chunk0", {0}, start[0] + 200, lambda x: _flip(x, start[0] + 200)),
        ("flip_header_length", {3}, start[3] + 8, lambda x: _flip(x, start[3] + 8, 6)),
        ("flip_header_opcode", {3}, start[3], lambda x: _flip(x, start[3], 0)),
        ("zero_block", {2, 3}, end[2] - 2048, lambda x: _zero(x, end[2] - 2048, 8192)),
    ]:
        out.append(
            Case(f"noindex_{name}", bad(d)[:cut], damaged, [spot, cut], warnings=2, indexed=False)
        )
    return out
