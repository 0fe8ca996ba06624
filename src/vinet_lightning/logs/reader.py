"""Read ROS 2 logs robustly: bare .mcap files and rosbag2 directories, by path or glob.

MCAP files are read record by record (``recovery.McapScan``): the schemas, channels and chunk
index come from the summary when it is intact, so a damaged chunk loses only its own messages;
a file without footer (a recorder killed mid-run) yields everything before the break, and a
damaged record is skipped up to the next chunk that verifies. Each loss is one warning naming
file, byte range and time range. rosbag2 directories whose storage is MCAP go through the same
reader; sqlite3 bags and ROS 1 bags go through ``rosbags``.
"""

from __future__ import annotations

import glob
import io
import struct
import warnings
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vinet_lightning.errors import LogError
from vinet_lightning.logs.fastcdr import fast_decoder
from vinet_lightning.logs.recovery import GoodChunk, McapScan, describe_loss
from vinet_lightning.msgs import MSGDEFS

__all__ = ["LogData", "LogWarning", "find_logs", "log_files", "read_log", "typestore"]


class LazyMessages(Sequence):
    """(log time, message) pairs of one topic, decoded from raw payloads when accessed."""

    def __init__(self, raw: list[tuple[int, bytes]], decode: Any) -> None:
        self.raw, self.decode = raw, decode

    def __len__(self) -> int:
        return len(self.raw)

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [(t, self.decode(d, t)) for t, d in self.raw[i]]
        t, d = self.raw[i]
        return t, self.decode(d, t)


class LogWarning(UserWarning):
    """A recoverable problem in a log (truncation, corrupt chunk, dropped messages)."""


@dataclass
class LogData:
    """What one pass over a log yields: decoded messages of the requested topics, all times."""

    path: Path
    kind: str  # "mcap" | "rosbag2" | "rosbag1"
    types: dict[str, str] = field(default_factory=dict)  # topic -> message type (all topics)
    times: dict[str, np.ndarray] = field(default_factory=dict)  # topic -> log times (ns, int64)
    messages: dict[str, list[tuple[int, Any]]] = field(default_factory=dict)  # decoded, file order
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    # topics of high-rate fixed-layout types: undecoded payloads (decoded in bulk by streams;
    # their ``messages`` entry decodes one by one on access)
    raw: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)

    def warn(self, text: str) -> None:
        """Record and emit a LogWarning prefixed with this log's path."""
        msg = f"{self.path}: {text}"
        self.warnings.append(msg)
        warnings.warn(msg, LogWarning, stacklevel=3)


def find_logs(sources: str | Path | Iterable[str | Path]) -> list[Path]:
    """Expand paths, globs and folders to a sorted list of logs (.mcap files, rosbag2 dirs, .bag).

    A folder that is not a rosbag2 directory is searched recursively (a dataset folder).
    Raises LogError when a source matches nothing.
    """
    if isinstance(sources, (str, Path)):
        sources = [sources]
    found: list[Path] = []
    for src in sources:
        src_s = str(src)
        matches = sorted(glob.glob(src_s, recursive=True)) if glob.has_magic(src_s) else [src_s]
        hits: list[Path] = []
        for m in matches:
            p = Path(m)
            if p.is_dir() and (p / "metadata.yaml").is_file():
                hits.append(p)
            elif p.is_dir():
                bags = {q.parent for q in p.rglob("metadata.yaml")}
                hits.extend(sorted(bags))
                hits.extend(
                    q for q in sorted(p.rglob("*.mcap")) if not any(b in q.parents for b in bags)
                )
                hits.extend(sorted(p.rglob("*.bag")))
            elif p.is_file() and p.suffix in (".mcap", ".bag"):
                hits.append(p)
        if not hits:
            raise LogError(
                f"{src_s}: no logs found (expected a .mcap file, a rosbag2 directory with "
                "metadata.yaml, a folder or glob holding them)"
            )
        found.extend(hits)
    return sorted(dict.fromkeys(p.resolve() for p in found))


def log_files(path: Path) -> list[Path]:
    """The files whose bytes make up a log (for content hashing)."""
    if path.is_dir():
        return sorted(q for q in path.iterdir() if q.is_file())
    return [path]


def read_log(
    path: str | Path, topics: Collection[str] | None = None, *, decode: bool = True
) -> LogData:
    """One pass over a log: times of every topic, decoded messages of ``topics`` (None: all).

    With ``decode=False`` only types, times and metadata are collected (for ``inspect``).
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such log")
    if path.is_dir():
        meta = path / "metadata.yaml"
        if not meta.is_file():
            raise LogError(f"{path}: a directory without metadata.yaml is not a rosbag2 log")
        info = _bag_info(meta)
        mode = str(info.get("compression_mode", "") or "").upper()
        if mode == "MESSAGE":
            raise LogError(
                f"{meta}: compression_mode MESSAGE (each message compressed) is not supported; "
                "decompress the bag first (`ros2 bag convert`) or record with -s mcap and "
                "storage-level compression"
            )
        if info.get("storage_identifier") == "mcap":
            data = LogData(path=path, kind="rosbag2")
            for rel in info.get("relative_file_paths", []):
                _read_mcap(path / rel, data, topics, decode)
            _finish(data)
            return data
        return _read_rosbags(path, "rosbag2", topics, decode)
    if path.suffix == ".bag":
        return _read_rosbags(path, "rosbag1", topics, decode)
    data = LogData(path=path, kind="mcap")
    _read_mcap(path, data, topics, decode)
    _finish(data)
    return data


def _bag_info(meta: Path) -> dict:
    try:
        doc = yaml.safe_load(meta.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise LogError(f"{meta}: malformed rosbag2 metadata: {exc}") from None
    return doc.get("rosbag2_bagfile_information", {})


def _finish(data: LogData) -> None:
    data.times = {k: np.asarray(v, dtype=np.int64) for k, v in data.times.items()}


def _read_mcap(file: Path, data: LogData, topics: Collection[str] | None, decode: bool) -> None:
    """Stream one MCAP file's records into ``data``, surviving truncation and damage."""
    from mcap.records import Channel, Metadata, Schema
    from mcap_ros2.decoder import DecoderFactory

    if not file.is_file():
        raise LogError(f"{file}: no such file (listed in the rosbag2 metadata)")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    raws: dict[int, list] = {}  # channel id -> the raw list of its topic
    routes: dict[int, tuple] = {}  # channel id -> (its topic's times, raw list or None)
    # a damaged log may lose the record that defines a channel (or its schema) while later
    # chunks still hold its messages: they wait here until the definition turns up (in the
    # summary, say) and are dropped, reported, if it never does
    pending: dict[int, list[tuple[int, bytes]]] = {}
    waiting: dict[int, list[Channel]] = {}  # schema id -> channels that need it
    resort: set[str] = set()  # topics that got late messages out of file order
    factory = DecoderFactory()
    n_msgs = 0
    times = data.times
    messages = data.messages
    label = "" if file == data.path else f"{file.name}: "

    def on_message(ch_id: int, t_log: int, payload: Any) -> None:
        nonlocal n_msgs
        ch = channels.get(ch_id)
        if ch is None:
            pending.setdefault(ch_id, []).append((t_log, bytes(payload)))
            return
        n_msgs += 1
        times[ch.topic].append(t_log)
        if not decode or (topics is not None and ch.topic not in topics):
            routes[ch_id] = (times[ch.topic], None)
            return
        raw = raws.get(ch_id)
        if raw is None:
            # messages are kept as bytes and decoded when used (high-rate fixed-layout types
            # in bulk by streams, others one by one): most of a log is never decoded
            dec = _mcap_decoder(factory, file, ch, schemas.get(ch.schema_id))
            if ch.topic not in data.raw:
                data.raw[ch.topic] = []
                messages[ch.topic] = LazyMessages(data.raw[ch.topic], _checked(dec, file, ch.topic))
            raw = raws[ch_id] = data.raw[ch.topic]
            routes[ch_id] = (times[ch.topic], raw)
        raw.append((t_log, bytes(payload)))

    def on_record(rec: Any) -> None:
        if isinstance(rec, Schema):
            if rec.id not in schemas:
                schemas[rec.id] = rec
                for ch in waiting.pop(rec.id, []):
                    on_record(ch)
        elif isinstance(rec, Channel):
            if rec.id in channels:
                return  # the summary's copy came first
            if rec.schema_id and rec.schema_id not in schemas:
                waiting.setdefault(rec.schema_id, []).append(rec)
                return
            channels[rec.id] = rec
            schema = schemas.get(rec.schema_id)
            data.types.setdefault(rec.topic, schema.name if schema else "")
            if not isinstance(times.get(rec.topic), list):
                times[rec.topic] = list(times.get(rec.topic, []))
            late = pending.pop(rec.id, None)
            if late:
                if times[rec.topic]:
                    resort.add(rec.topic)
                for t, payload in late:
                    on_message(rec.id, t, payload)
        elif isinstance(rec, Metadata):
            data.metadata[rec.name] = dict(rec.metadata)

    def scan_chunk(raw: bytes, others: dict[int, Any]) -> None:
        """Route a checked chunk's records in order (messages parsed inline: the hot loop)."""
        nonlocal n_msgs
        end = len(raw)
        unpack = _MSG_REC.unpack_from
        get = routes.get
        pos = n = 0
        while pos < end:
            if pos + 31 <= end:
                op, length, ch, _, t = unpack(raw, pos)
            else:
                op, length = _REC_HEAD.unpack_from(raw, pos)
            nxt = pos + 9 + length
            if op == 0x05:
                route = get(ch)
                if route is not None:
                    route[0].append(t)
                    if route[1] is not None:
                        route[1].append((t, raw[pos + 31 : nxt]))
                    n += 1
                else:
                    n_msgs += n
                    n = 0
                    on_message(ch, t, raw[pos + 31 : nxt])  # a channel's first message
            elif pos in others:
                on_record(others[pos])
            pos = nxt
        n_msgs += n

    if file.suffix == ".zstd":  # rosbag2 --compression-mode file: a zstd-compressed .mcap
        import zstandard

        try:
            with file.open("rb") as zf:
                fh: Any = io.BytesIO(zstandard.ZstdDecompressor().stream_reader(zf).read())
        except zstandard.ZstdError as exc:
            raise LogError(f"{file}: cannot decompress ({exc})") from None
        size = len(fh.getbuffer())
    else:
        fh = file.open("rb", buffering=1 << 20)
        size = file.stat().st_size
    try:
        scan = McapScan(fh, size, str(file))
        for item in scan.items():
            if isinstance(item, GoodChunk):
                scan_chunk(item.raw, item.others)
            elif isinstance(item, tuple):  # a message outside chunks
                scan_chunk(item[1], {})
            else:
                on_record(item)
    finally:
        fh.close()
    for note in scan.notes:
        data.warn(label + note)
    for loss in scan.losses:
        data.warn(label + describe_loss(loss, n_msgs))
    for ch in (c for group in waiting.values() for c in group):
        pending.setdefault(ch.id, [])
    if pending:
        late = [t for group in pending.values() for t, _ in group]
        span = f" (log times {min(late) / 1e9:.3f} s to {max(late) / 1e9:.3f} s)" if late else ""
        data.warn(
            f"{label}{len(late)} messages on channel id(s) {', '.join(map(str, sorted(pending)))}"
            f"{span} whose channel or schema definition was lost with the damaged bytes: dropped"
        )
    for topic in resort:
        times[topic].sort()
        if topic in data.raw:
            data.raw[topic].sort(key=lambda m: m[0])


def _checked(dec: Any, file: Path, topic: str) -> Any:
    def decode(d: bytes, t: int) -> Any:
        try:
            return dec(d)
        except Exception as exc:  # a single undecodable message is a broken log
            raise LogError(
                f"{file}: topic {topic}: cannot decode message at log time {t / 1e9:.6f} s: {exc}"
            ) from None

    return decode


_MSG_REC = struct.Struct("<BQHIQ")  # opcode, length, channel id, sequence, log time
_REC_HEAD = struct.Struct("<BQ")  # opcode, length


def _mcap_decoder(factory: Any, file: Path, ch: Any, schema: Any) -> Any:
    if schema is None:
        raise LogError(f"{file}: topic {ch.topic}: no schema; cannot decode its messages")
    if ch.message_encoding != "cdr" or schema.encoding != "ros2msg":
        raise LogError(
            f"{file}: topic {ch.topic}: unsupported encoding {ch.message_encoding!r}/"
            f"{schema.encoding!r} for type {schema.name!r}; expected ROS 2 cdr with ros2msg "
            "schemas (as `ros2 bag record -s mcap` writes)"
        )
    try:
        dec = factory.decoder_for(ch.message_encoding, schema)
    except Exception as exc:
        raise LogError(
            f"{file}: topic {ch.topic}: cannot parse the definition of {schema.name!r}: {exc}"
        ) from None
    if dec is None:
        raise LogError(f"{file}: topic {ch.topic}: no decoder for {schema.name!r}")

    return fast_decoder(schema.name, dec)


def typestore() -> Any:
    """ROS 2 Humble types plus this project's messages (for bags without definitions)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    extra: dict = {}
    for name, text in MSGDEFS.items():
        if name.startswith("vinet_msgs/"):
            own = text.split("=" * 80)[0]
            extra.update(get_types_from_msg(own, name))
    store.register(extra)
    return store


def _read_rosbags(path: Path, kind: str, topics: Collection[str] | None, decode: bool) -> LogData:
    """Read a sqlite3 rosbag2 directory or a ROS 1 bag through ``rosbags``."""
    from rosbags.highlevel import AnyReader

    data = LogData(path=path, kind=kind)
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            for conn in reader.connections:
                data.types.setdefault(conn.topic, conn.msgtype)
                data.times.setdefault(conn.topic, [])
            for conn, t, raw in reader.messages():
                data.times[conn.topic].append(t)
                if not decode or (topics is not None and conn.topic not in topics):
                    continue
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception as exc:
                    raise LogError(
                        f"{path}: topic {conn.topic}: cannot decode message at log time "
                        f"{t / 1e9:.6f} s as {conn.msgtype}: {exc}"
                    ) from None
                data.messages.setdefault(conn.topic, []).append((t, msg))
    except LogError:
        raise
    except Exception as exc:
        raise LogError(f"{path}: cannot read {kind} log: {exc}") from None
    _finish(data)
    return data
