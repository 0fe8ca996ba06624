"""What survives in a damaged MCAP file: the footer and summary, verified chunks, lost byte ranges.

``McapScan`` walks the data section record by record. With an intact footer and summary (its CRC
checks) the schemas, channels and chunk index come from the summary first, so a damaged chunk
loses only its own messages and the walk goes on at the next indexed offset. Without a summary
(a truncated file, or a summary whose CRC fails) the walk resynchronises after a damaged record
at the next chunk record that decompresses and matches its CRC. Every lost byte range becomes one
``Loss``; the reader and ``repair`` report each with ``describe_loss``. Nothing unverifiable is
ever yielded: a chunk is used only whole, after its CRC (or, without one, its record structure)
checks.
"""

from __future__ import annotations

import bisect
import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from vinet_lightning.errors import LogError

__all__ = ["MAGIC", "GoodChunk", "Loss", "McapScan", "check_chunk", "describe_loss"]

MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")  # opcode, record length
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, crc
_FOOTER_LEN = 9 + 20
_DATA_END = b"\x0f" + struct.pack("<Q", 4)  # DataEnd: opcode, length 4 (then its CRC)
_CODECS = {b"": "", b"zstd": "zstd", b"lz4": "lz4"}

# opcodes (MCAP spec)
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX = 1, 2, 3, 4, 5, 6, 7
ATTACHMENT, METADATA, DATA_END = 9, 12, 15
_SUMMARY_OPS = {8, 10, 11, 13, 14}  # chunk/attachment/metadata indexes, statistics, offsets
_KNOWN_OPS = {
    HEADER,
    FOOTER,
    SCHEMA,
    CHANNEL,
    MESSAGE,
    CHUNK,
    MESSAGE_INDEX,
    ATTACHMENT,
    METADATA,
    DATA_END,
} | _SUMMARY_OPS


@dataclass
class Loss:
    """One damaged byte range [start, end) and what it held, as far as can be known."""

    start: int
    end: int
    reason: str
    t0: int | None = None  # log times (ns) of the messages lost, when known
    t1: int | None = None
    times_from: str = ""  # "index" (the summary's chunk index), "header" (the chunk's own
    # header) or "neighbours" (between the last message before and the first after)
    messages: int | None = None  # messages lost, from the message indexes, when readable
    chunks: int = 0  # chunk records lost
    t_before: int = 0  # the newest log time kept before the range
    truncated: bool = False  # the range runs to the end of a file without footer
    in_summary: bool = False  # after the data section: no messages were lost


@dataclass
class GoodChunk:
    """A chunk whose records passed verification: decompressed records, schemas/channels."""

    start: int
    end: int
    message_start_time: int
    message_end_time: int
    compression: str
    raw: bytes
    others: dict[int, Any]  # offset in ``raw`` -> parsed Schema/Channel record


@dataclass
class _Summary:
    start: int  # = the end of the data section
    schemas: list = field(default_factory=list)
    channels: list = field(default_factory=list)
    chunks: list = field(default_factory=list)  # ChunkIndex records, by offset
    metadata_offsets: list[int] = field(default_factory=list)
    attachment_offsets: list[int] = field(default_factory=list)


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=max(size, 1))
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    if compression == "":
        return bytes(data)
    raise ValueError(f"unsupported compression {compression!r}")


def check_chunk(raw: bytes) -> dict[int, Any]:
    """Check a decompressed chunk's record structure before any of it is used (a damaged chunk
    raises and is skipped whole); returns its schema and channel records, parsed, by offset."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Schema

    end = len(raw)
    unpack = _HEAD.unpack_from
    others: dict[int, Any] = {}
    pos = 0
    while pos < end:
        if pos + 9 > end:
            raise ValueError("record header runs past the chunk's end")
        opcode, length = unpack(raw, pos)
        nxt = pos + 9 + length
        if nxt > end:
            raise ValueError("record runs past the chunk's end")
        if opcode == MESSAGE:
            if length < 22:
                raise ValueError("message record too short")
        elif opcode in (SCHEMA, CHANNEL):
            stream = ReadDataStream(io.BytesIO(raw[pos + 9 : nxt]))
            others[pos] = Channel.read(stream) if opcode == CHANNEL else Schema.read(stream)
            if stream.count != length:
                raise ValueError("schema or channel record of the wrong length")
        elif opcode not in _KNOWN_OPS:
            raise ValueError(f"unknown record opcode 0x{opcode:02x} inside the chunk")
        pos = nxt
    return others


def _parse(cls: Any, body: bytes) -> Any:
    """A top-level record of ``cls`` from its body; raises unless it spans the body exactly."""
    from mcap.data_stream import ReadDataStream

    stream = ReadDataStream(io.BytesIO(body))
    rec = cls.read(stream)
    if stream.count != len(body):
        raise ValueError(f"{cls.__name__} record of the wrong length")
    return rec


class McapScan:
    """One pass over an MCAP file (an open binary file handle of ``size`` bytes).

    Iterate ``items()``: the Schema, Channel, Metadata and Attachment records, top-level message
    records (as ``("message", record bytes)``) and ``GoodChunk``s, in file order, the summary's
    schemas and channels first when it is intact. ``header`` is the Header record (or None),
    ``losses`` what was skipped, ``notes`` damage that lost no message (a damaged summary, say).
    """

    def __init__(self, fh: Any, size: int, name: str = "") -> None:
        self.fh, self.size, self.name = fh, size, name
        self.losses: list[Loss] = []
        self.notes: list[str] = []
        self.header: Any = None
        self.saw_footer = False
        self._summary_damaged = False  # a footer that is there but cannot be trusted
        self._last_t = 0  # newest message end time of what was kept so far
        self._open_loss: Loss | None = None  # the loss that the next kept item ends
        self._check_magic()
        self.header = self._peek_header()
        self.summary = self._read_summary()
        s = self.summary
        self._index = {c.chunk_start_offset: c for c in s.chunks} if s else {}
        known = set(self._index)
        if s:
            known |= set(s.metadata_offsets) | set(s.attachment_offsets)
        self._known = sorted(known)

    # -- the two ends of the file -------------------------------------------------------------

    def _check_magic(self) -> None:
        self.fh.seek(0)
        head = self.fh.read(9)
        if head[:8] == MAGIC:
            return
        # a bit flip in the magic bytes of a file whose first record is still a Header
        wrong = sum(a != b for a, b in zip(head[:8], MAGIC))
        if len(head) == 9 and wrong <= 2 and head[8] == HEADER:
            self.notes.append("damaged magic bytes at the start of the file: read anyway")
            return
        raise LogError(f"{self.name}: not an MCAP file (bad magic bytes)")

    def _peek_header(self) -> Any:
        """The Header record (profile, library) when the first record is an intact one."""
        from mcap.records import Header

        self.fh.seek(8)
        h = self.fh.read(9)
        if len(h) < 9 or h[0] != HEADER:
            return None
        (length,) = struct.unpack_from("<Q", h, 1)
        if length > 1 << 16:
            return None
        try:
            return _parse(Header, self.fh.read(length))
        except Exception:
            return None

    def _read_summary(self) -> _Summary | None:
        """The summary section when the footer and its CRC check; None otherwise (a note says
        why, unless the file simply has no footer: that is reported as a truncation)."""
        from mcap.records import Channel, ChunkIndex, Schema

        fh, size = self.fh, self.size
        foot_at = size - 8 - _FOOTER_LEN
        if foot_at < 8:
            return None
        fh.seek(foot_at)
        tail = fh.read(_FOOTER_LEN + 8)
        op, length, start, _, crc = _FOOTER.unpack_from(tail, 0)
        if tail[-8:] != MAGIC or op != FOOTER or length != 20:
            if tail[-8:] == MAGIC or op == FOOTER:  # damaged rather than absent
                self._summary_damaged = True
                self.notes.append(
                    f"damaged footer at bytes {foot_at}-{size}: read the data section record by "
                    "record instead of through its summary"
                )
            return None
        self.saw_footer = True
        if start == 0:
            return None  # a file written without summary
        if not 8 < start <= foot_at:
            self._summary_damaged = True
            self.notes.append(f"footer points outside the file (summary at byte {start}): ignored")
            return None
        fh.seek(start)
        block = fh.read(foot_at - start)
        if crc and zlib.crc32(tail[: 1 + 8 + 16], zlib.crc32(block)) != crc:
            self._summary_damaged = True
            self.notes.append(
                f"damaged summary or footer (CRC mismatch) at bytes {start}-{size}: ignored; "
                "read the data section record by record"
            )
            return None
        s = _Summary(start=start)
        pos = 0
        try:
            while pos < len(block):
                op, length = _HEAD.unpack_from(block, pos)
                body = block[pos + 9 : pos + 9 + length]
                if len(body) < length:
                    raise ValueError("record runs past the summary's end")
                if op == SCHEMA:
                    s.schemas.append(_parse(Schema, body))
                elif op == CHANNEL:
                    s.channels.append(_parse(Channel, body))
                elif op == 8:
                    s.chunks.append(_parse(ChunkIndex, body))
                elif op == 13:  # metadata index: offset first
                    s.metadata_offsets.append(struct.unpack_from("<Q", body)[0])
                elif op == 10:  # attachment index
                    s.attachment_offsets.append(struct.unpack_from("<Q", body)[0])
                pos += 9 + length
        except Exception as exc:  # CRC 0 (not written) and a broken record: do without it
            self._summary_damaged = True
            self.notes.append(f"unreadable summary at byte {start + pos} ({exc}): ignored")
            return None
        s.chunks.sort(key=lambda c: c.chunk_start_offset)
        return s

    # -- the data section ---------------------------------------------------------------------

    def items(self) -> Iterator[Any]:
        """Everything intact, in file order (see the class docstring)."""
        s = self.summary
        if s:
            yield from sorted(s.schemas, key=lambda r: r.id)
            yield from sorted(s.channels, key=lambda r: r.id)
        data_end = s.start if s else self.size
        in_summary = False
        fh = self.fh
        pos = 8
        fh.seek(pos)
        while pos < data_end:
            h = fh.read(9)
            problem = item = None
            end = pos + 9
            if len(h) < 9:
                problem = "the file ends inside a record header"
            else:
                op, length = _HEAD.unpack(h)
                end = pos + 9 + length
                problem = self._framing(pos, op, end, data_end)
            if problem is None:
                try:
                    item, stop = self._record(pos, op, length, end, in_summary)
                except Exception as exc:
                    problem = f"{type(exc).__name__}: {exc}"
            if problem is not None:
                pos = self._skip_damage(pos, problem, data_end, in_summary)
                fh.seek(pos)
                continue
            if item is not None:
                if isinstance(item, Loss):
                    self._add_loss(item)
                else:
                    yield item
            if op == DATA_END:
                in_summary = True
                if s or self._summary_damaged:
                    break
            if stop:
                break
            pos = end
        else:
            if not s and not self.saw_footer and not (self.losses and self.losses[-1].truncated):
                self._add_loss(Loss(pos, pos, "no footer", truncated=True, in_summary=in_summary))

    def _framing(self, pos: int, op: int, end: int, data_end: int) -> str | None:
        """Why the record at ``pos`` cannot be what its header says, or None."""
        if end > self.size:
            return "a record runs past the end of the file"
        if end > data_end:
            return "a record runs into the summary section"
        if op not in _KNOWN_OPS:
            return f"unknown record opcode 0x{op:02x}"
        if self._index and pos in self._index and op != CHUNK:
            return "no chunk record where the chunk index points"
        if self._known:
            k = self._next_known(pos)
            if k is not None and k < end:
                return "a record overlaps the next indexed record"
        return None

    def _record(self, pos: int, op: int, length: int, end: int, in_summary: bool):
        """Read one well-framed record: (item to yield or a Loss or None, stop scanning)."""
        from mcap.records import Attachment, Channel, Header, Metadata, Schema

        fh = self.fh
        if op == CHUNK:
            body = fh.read(length)
            return self._chunk(pos, end, body), False
        if op == MESSAGE_INDEX:
            if length < 6:
                raise ValueError("message index record too short")
            head = fh.read(6)
            (n_bytes,) = struct.unpack_from("<I", head, 2)
            if n_bytes != length - 6 or n_bytes % 16:
                raise ValueError("message index record of the wrong length")
            fh.seek(end)
            lost = self._open_loss
            if lost is not None and lost.end == pos:  # the index of the chunk just lost
                lost.end = end
                if lost.times_from != "index":  # (the summary's count is already there)
                    lost.messages = (lost.messages or 0) + n_bytes // 16
            return None, False
        if op in (SCHEMA, CHANNEL, METADATA, MESSAGE, HEADER, ATTACHMENT, FOOTER, DATA_END):
            body = fh.read(length)
            if len(body) < length:
                raise EOFError("the file ends inside a record")
            if op == MESSAGE:
                if length < 22:
                    raise ValueError("message record too short")
                self._kept(struct.unpack_from("<Q", body, 6)[0], None)
                return ("message", _HEAD.pack(op, length) + body), False
            if op == HEADER:
                if pos != 8:
                    raise ValueError("a header record after the start of the file")
                self.header = _parse(Header, body)
                return None, False
            if op == FOOTER:
                if self.summary is not None:
                    raise ValueError("a footer record inside the data section")
                self.saw_footer = True
                return None, True
            if op == DATA_END:
                if length != 4:
                    raise ValueError("data end record of the wrong length")
                return None, False
            cls = {SCHEMA: Schema, CHANNEL: Channel, METADATA: Metadata, ATTACHMENT: Attachment}
            rec = _parse(cls[op], body)
            if op == ATTACHMENT and not _attachment_ok(body):
                raise ValueError("attachment CRC mismatch")
            if in_summary and op not in (SCHEMA, CHANNEL):
                return None, False
            if op in (METADATA, ATTACHMENT):
                self._kept(None, None)
            return rec, False
        fh.seek(end)  # summary records (a summary that the footer does not point to)
        return None, False

    def _chunk(self, pos: int, end: int, body: bytes) -> GoodChunk | Loss:
        got = _verify_chunk(pos, end, body)
        if isinstance(got, GoodChunk):
            self._kept(got.message_start_time, got.message_end_time)
        return got

    # -- losses -------------------------------------------------------------------------------

    def _next_known(self, pos: int) -> int | None:
        i = bisect.bisect_right(self._known, pos)
        return self._known[i] if i < len(self._known) else None

    def _skip_damage(self, pos: int, problem: str, data_end: int, in_summary: bool) -> int:
        """Record the loss from ``pos`` and return where reading resumes."""
        if self._index:  # the chunk index says where the next records start
            nxt = self._next_known(pos)
            resume = nxt if nxt is not None else data_end
        else:
            resume = _search(self.fh, pos + 1, self.size)
        truncated = resume >= self.size and not self.saw_footer
        loss = Loss(pos, resume, problem, truncated=truncated, in_summary=in_summary)
        self.fh.seek(pos)
        head = self.fh.read(9 + 16)
        if len(head) == 25 and head[0] == CHUNK:  # a cut or broken chunk: its header's times
            t0, t1 = struct.unpack_from("<QQ", head, 9)
            if self._last_t <= t0 <= t1:
                loss.t0, loss.t1, loss.times_from = t0, t1, "header"
        self._add_loss(loss)
        return resume

    def _add_loss(self, loss: Loss) -> None:
        s = self.summary
        prev = self._open_loss
        if prev is not None and prev.end == loss.start:  # one damaged region, one report
            prev.end = loss.end
            prev.reason = prev.reason if prev.chunks else loss.reason
            prev.truncated |= loss.truncated
            prev.chunks += loss.chunks
            if loss.t0 is not None and prev.times_from == "header":
                prev.t1 = max(prev.t1 or 0, loss.t1 or 0)
            elif prev.times_from == "header":  # it runs on past that chunk: bound by neighbours
                prev.t0, prev.t1, prev.times_from = prev.t_before or prev.t0, None, "neighbours"
                prev.messages = None
            loss = prev
        else:
            loss.t_before = self._last_t
            self.losses.append(loss)
        self._open_loss = loss
        if s:  # the chunk index says exactly which chunks and times the range held
            inside = [c for c in s.chunks if loss.start <= c.chunk_start_offset < loss.end]
            if inside:
                loss.t0 = min(c.message_start_time for c in inside)
                loss.t1 = max(c.message_end_time for c in inside)
                loss.times_from, loss.chunks = "index", len(inside)
                loss.messages = _count_indexed(self.fh, inside)
            elif loss.times_from != "header":
                loss.messages = 0
        elif loss.times_from == "" and not loss.in_summary:
            loss.t0, loss.times_from = self._last_t or None, "neighbours"

    def _kept(self, t0: int | None, t1: int | None) -> None:
        """Something intact was read: it closes the open loss (its time range ends here)."""
        lost = self._open_loss
        if lost is not None:
            if lost.times_from == "neighbours" and t0 is not None:
                lost.t1 = t0
            self._open_loss = None
        if t1 is not None and t1 > self._last_t:
            self._last_t = t1
        elif t0 is not None and t0 > self._last_t:
            self._last_t = t0


def _verify_chunk(pos: int, end: int, body: bytes) -> GoodChunk | Loss:
    """Verify a chunk record; a Loss (its whole byte range) if anything is wrong."""
    t0 = t1 = None
    try:
        if len(body) < 40:
            raise ValueError("chunk record too short")
        t0, t1, size, crc, n = _CHUNK_HEAD.unpack_from(body, 0)
        comp = _CODECS.get(bytes(body[32 : 32 + n]))
        if comp is None:
            raise ValueError(f"unknown compression {bytes(body[32 : 32 + min(n, 16)])!r}")
        (n_rec,) = struct.unpack_from("<Q", body, 32 + n)
        a = 40 + n
        if a + n_rec != len(body):
            raise ValueError("chunk records of the wrong length")
        raw = _decompress(comp, body[a:], size)
        if crc:
            if zlib.crc32(raw) != crc:  # (a wrong size field alone does not lose the chunk)
                raise ValueError("CRC mismatch")
        elif len(raw) != size:
            raise ValueError("decompressed size differs from the chunk header")
        others = check_chunk(raw)
    except Exception as exc:
        loss = Loss(pos, end, f"corrupt chunk ({type(exc).__name__}: {exc})", chunks=1)
        if t0 is not None and t0 <= t1:
            loss.t0, loss.t1, loss.times_from = t0, t1, "header"
        return loss
    return GoodChunk(pos, end, t0, t1, comp, raw, others)


def _attachment_ok(body: bytes) -> bool:
    (crc,) = struct.unpack_from("<I", body, len(body) - 4)
    return not crc or zlib.crc32(body[:-4]) == crc


def _count_indexed(fh: Any, chunks: list) -> int | None:
    """Messages held by these indexed chunks, from their message index records."""
    here = fh.tell()
    total = 0
    try:
        for c in chunks:
            if not c.message_index_offsets:
                continue
            at = min(c.message_index_offsets.values())
            fh.seek(at)
            block = fh.read(c.message_index_length)
            pos = 0
            while pos + 15 <= len(block):
                op, length, _, n_bytes = struct.unpack_from("<BQHI", block, pos)
                if op != MESSAGE_INDEX or n_bytes != length - 6:
                    return None
                total += n_bytes // 16
                pos += 9 + length
    finally:
        fh.seek(here)
    return total


def _search(fh: Any, start: int, size: int, window: int = 1 << 22) -> int:
    """The offset of the next chunk record after ``start`` that verifies (or of a DataEnd
    record, where the summary section begins); ``size`` when there is none."""
    pos = start
    while pos < size:
        fh.seek(pos)
        buf = fh.read(window + 64)
        if not buf:
            break
        limit = min(len(buf), window)
        hits = []
        for pattern in (b"\x06", _DATA_END):
            i = buf.find(pattern, 0, limit)
            while i >= 0:
                hits.append(i)
                if pattern == _DATA_END:
                    break
                i = buf.find(pattern, i + 1, limit)
        for i in sorted(hits):
            at = pos + i
            if buf.startswith(_DATA_END, i) and at + 13 <= size:
                return at
            if _plausible_chunk(buf, i, at, size) and _chunk_verifies(fh, at, size):
                return at
        pos += limit
    return size


def _plausible_chunk(buf: bytes, i: int, at: int, size: int) -> bool:
    """A cheap test of a candidate chunk record's header (most candidates fail here)."""
    if i + 9 + 40 > len(buf):
        return True  # too near the window's end to tell: verify
    _, length = _HEAD.unpack_from(buf, i)
    if at + 9 + length > size or length < 40:
        return False
    t0, t1, _, _, n = _CHUNK_HEAD.unpack_from(buf, i + 9)
    if n not in (0, 3, 4) or t0 > t1:
        return False
    if i + 9 + 40 + n > len(buf):
        return True  # verify
    if bytes(buf[i + 41 : i + 41 + n]) not in _CODECS:
        return False
    (n_rec,) = struct.unpack_from("<Q", buf, i + 41 + n)
    return 40 + n + n_rec == length


def _chunk_verifies(fh: Any, at: int, size: int) -> bool:
    fh.seek(at)
    h = fh.read(9)
    if len(h) < 9:
        return False
    op, length = _HEAD.unpack(h)
    if op != CHUNK or at + 9 + length > size:
        return False
    body = fh.read(length)
    if len(body) < length:
        return False
    return isinstance(_verify_chunk(at, at + 9 + length, body), GoodChunk)


def describe_loss(loss: Loss, kept: int) -> str:
    """The one-line report of a loss (``kept``: messages recovered from the whole file)."""

    def sec(t: int | None) -> str:
        return f"{t / 1e9:.3f} s" if t else "none"

    if loss.in_summary:
        where = (
            f"ends at byte {loss.end}"
            if loss.start == loss.end
            else f"is cut or damaged at bytes {loss.start}-{loss.end} ({loss.reason})"
        )
        return (
            f"no footer after {kept} messages: the summary section {where}; every message of the "
            "data section recovered"
        )
    if loss.start == loss.end:
        return f"no footer after {kept} messages: recovered what precedes the break"
    what = (
        f"{loss.messages} messages"
        if loss.messages is not None
        else "an unknown number of messages"
    )
    if loss.times_from in ("index", "header"):
        when = f" from {sec(loss.t0)} to {sec(loss.t1)}"
    elif loss.times_from == "neighbours" and loss.t1 is not None:
        when = f" between {sec(loss.t0)} and {sec(loss.t1)}"
    else:
        when = f" after {sec(loss.t0)}" if loss.t0 else ""
    if loss.truncated:
        before = f"last log time {sec(loss.t_before)}" if loss.t_before else "no message before"
        return (
            f"truncated or corrupt at bytes {loss.start}-{loss.end} (the end of the file; "
            f"{loss.reason}), {before}: {what}{when} lost; "
            f"recovered the {kept} messages that precede the break"
        )
    head = (
        loss.reason if loss.reason.startswith("corrupt chunk") else f"damaged bytes ({loss.reason})"
    )
    return f"{head} at bytes {loss.start}-{loss.end} holding {what}{when}: skipped"
