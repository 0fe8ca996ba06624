"""Repair a damaged MCAP log: rewrite everything recoverable as a clean, indexed MCAP file.

What ``mcap recover`` of the MCAP project's CLI does, with this project's recovery rules
(``recovery.McapScan``): the original schemas, channels, metadata and attachments, and every
message of every chunk that verifies, written by the ``mcap`` library's Writer with a summary,
chunk and message indexes and statistics, so that indexed readers (Foxglove, ``mcap``,
``rosbags``) open it. Each loss is reported once; nothing is invented.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.atomic import atomic_path, check_overwrite
from vinet_lightning.errors import LogError, UserError
from vinet_lightning.logs.recovery import GoodChunk, McapScan, describe_loss

__all__ = ["RepairResult", "repair_log", "repair_log_with_bar"]

_MSG = struct.Struct("<BQHIQQ")  # opcode, length, channel id, sequence, log time, publish time


@dataclass
class RepairResult:
    """What ``repair_log`` wrote and what it could not recover."""

    source: Path
    out: Path
    messages: int = 0
    schemas: int = 0
    channels: int = 0
    metadata: int = 0
    attachments: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    lost: list[str] = field(default_factory=list)  # one line per loss or damage

    @property
    def intact(self) -> bool:
        """True when the source had nothing to repair."""
        return not self.lost

    def summary(self) -> str:
        """What was lost (one line each), what was written, and whether the log was intact."""
        span = (
            f", log times {self.start_ns / 1e9:.3f} s to {self.end_ns / 1e9:.3f} s"
            if self.start_ns is not None
            else ""
        )
        n = len(self.lost)
        return "\n".join(
            [f"lost: {line}" for line in self.lost]
            + [
                f"wrote {self.out}: {self.messages} messages on {self.channels} channels{span}, "
                f"{self.schemas} schemas, {self.metadata} metadata, {self.attachments} attachments",
                "nothing lost: the log was intact"
                if self.intact
                else f"{n} loss{'es' * (n > 1)} above",
            ]
        )


def repair_log(
    src: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RepairResult:
    """Write the recoverable content of the MCAP file ``src`` to ``out`` (atomically; refuses
    to overwrite unless ``force``). ``progress(bytes read, bytes in total)`` is called per chunk."""
    from mcap.writer import CompressionType, Writer

    src, out = Path(src), Path(out)
    if src.is_dir():
        raise LogError(
            f"{src}: a directory; repair takes one MCAP file (repair each .mcap of a rosbag2 "
            "directory on its own)"
        )
    if not src.is_file():
        raise LogError(f"{src}: no such file")
    if out.exists() and out.resolve() == src.resolve():
        raise UserError(f"{out}: the output must differ from the log being repaired")
    check_overwrite(out, force)
    size = src.stat().st_size
    res = RepairResult(source=src, out=out)
    with src.open("rb", buffering=1 << 20) as fh:
        scan = McapScan(fh, size, str(src))
        codec = (
            scan.summary.chunks[0].compression if scan.summary and scan.summary.chunks else "zstd"
        )
        compression = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}.get(
            codec, CompressionType.NONE
        )
        with atomic_path(out) as tmp, tmp.open("wb") as oh:
            writer = Writer(oh, compression=compression)
            header = scan.header
            library = "vinet_lightning repair" + (f" of {header.library}" if header else "")
            writer.start(profile=header.profile if header else "ros2", library=library)
            copy = _Copy(writer, res)
            for item in scan.items():
                if isinstance(item, GoodChunk):
                    copy.chunk(item.raw, item.others)
                    if progress:
                        progress(item.end, size)
                elif isinstance(item, tuple):  # a message outside chunks
                    copy.chunk(item[1], {})
                else:
                    copy.record(item)
            writer.finish()
            oh.flush()
            os.fsync(oh.fileno())
    res.lost = list(scan.notes) + [describe_loss(loss, res.messages) for loss in scan.losses]
    dropped = copy.dropped()
    if dropped:
        res.lost.append(dropped)
    if progress:
        progress(size, size)
    return res


class _Copy:
    """Records into the writer under new ids; messages wait for a late channel definition."""

    def __init__(self, writer: Any, res: RepairResult) -> None:
        self.w, self.res = writer, res
        self.schemas: dict[int, int] = {}  # source id -> written id
        self.channels: dict[int, int] = {}
        self.pending: dict[int, list[tuple]] = {}  # channel id -> messages waiting for it
        self.waiting: dict[int, list] = {}  # schema id -> channels waiting for it

    def record(self, rec: Any) -> None:
        from mcap.records import Attachment, Channel, Metadata, Schema

        w = self.w
        if isinstance(rec, Schema):
            if rec.id in self.schemas:
                return
            self.schemas[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
            self.res.schemas += 1
            for ch in self.waiting.pop(rec.id, []):
                self.record(ch)
        elif isinstance(rec, Channel):
            if rec.id in self.channels:
                return
            if rec.schema_id and rec.schema_id not in self.schemas:
                self.waiting.setdefault(rec.schema_id, []).append(rec)
                return
            self.channels[rec.id] = w.register_channel(
                rec.topic, rec.message_encoding, self.schemas.get(rec.schema_id, 0), rec.metadata
            )
            self.res.channels += 1
            for m in self.pending.pop(rec.id, []):
                self.message(rec.id, *m)
        elif isinstance(rec, Metadata):
            w.add_metadata(rec.name, dict(rec.metadata))
            self.res.metadata += 1
        elif isinstance(rec, Attachment):
            w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
            self.res.attachments += 1

    def message(self, ch: int, seq: int, t_log: int, t_pub: int, data: bytes) -> None:
        out = self.channels.get(ch)
        if out is None:
            self.pending.setdefault(ch, []).append((seq, t_log, t_pub, bytes(data)))
            return
        self.w.add_message(out, log_time=t_log, data=data, publish_time=t_pub, sequence=seq)
        res = self.res
        res.messages += 1
        res.start_ns = t_log if res.start_ns is None else min(res.start_ns, t_log)
        res.end_ns = t_log if res.end_ns is None else max(res.end_ns, t_log)

    def chunk(self, raw: bytes, others: dict[int, Any]) -> None:
        """The records of a verified chunk (or one top-level message record), in order."""
        end = len(raw)
        pos = 0
        while pos < end:
            op, length = struct.unpack_from("<BQ", raw, pos)
            nxt = pos + 9 + length
            if op == 0x05:
                _, _, ch, seq, t_log, t_pub = _MSG.unpack_from(raw, pos)
                self.message(ch, seq, t_log, t_pub, raw[pos + 31 : nxt])
            elif pos in others:
                self.record(others[pos])
            pos = nxt

    def dropped(self) -> str | None:
        """The report of messages whose channel (or schema) never turned up, if any."""
        for group in self.waiting.values():
            for ch in group:
                self.pending.setdefault(ch.id, [])
        n = sum(len(v) for v in self.pending.values())
        if not self.pending:
            return None
        ids = ", ".join(map(str, sorted(self.pending)))
        return (
            f"{n} messages on channel id(s) {ids} whose channel or schema definition was lost "
            "with the damaged bytes: dropped"
        )


def repair_log_with_bar(
    src: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    force: bool = False,
    quiet: bool = False,
) -> RepairResult:
    """:func:`repair_log` with a progress bar of the bytes scanned (none when ``quiet``); an
    existing ``out`` is refused (without ``force``) before the bar appears."""
    from tqdm import tqdm

    check_overwrite(out, force)
    with tqdm(total=0, unit="B", unit_scale=True, desc="repair", disable=quiet) as bar:

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

        return repair_log(src, out, force=force, progress=progress)
