"""Read ROS 2 logs robustly: bare .mcap files and rosbag2 directories, by path or glob.

MCAP files are read record by record (no reliance on the summary), so a file without footer
(a recorder killed mid-run) yields everything before the break, and a corrupt chunk is skipped;
both are reported as warnings naming file, byte offset and time. rosbag2 directories whose
storage is MCAP go through the same reader; sqlite3 bags and ROS 1 bags go through ``rosbags``.
"""

from __future__ import annotations

import glob
import io
import struct
import warnings
import zlib
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import yaml

from vinet_lightning.errors import LogError

__all__ = ["LogData", "LogWarning", "find_logs", "log_files", "read_log"]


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
    """Stream one MCAP file's records into ``data``, surviving truncation and bad chunks."""
    from mcap.records import Channel, Metadata, Schema
    from mcap_ros2.decoder import DecoderFactory

    if not file.is_file():
        raise LogError(f"{file}: no such file (listed in the rosbag2 metadata)")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    raws: dict[int, list] = {}  # channel id -> the raw list of its topic
    routes: dict[int, tuple] = {}  # channel id -> (its topic's times, raw list or None)
    factory = DecoderFactory()
    n_msgs = 0
    last_t = 0
    times = data.times
    messages = data.messages

    def on_message(ch_id: int, t_log: int, payload: Any) -> None:
        nonlocal n_msgs, last_t
        ch = channels.get(ch_id)
        if ch is None:
            data.warn(f"message on unknown channel id {ch_id} at t={t_log / 1e9:.6f} s skipped")
            return
        n_msgs += 1
        if t_log > last_t:
            last_t = t_log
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
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
            schema = schemas.get(rec.schema_id)
            data.types.setdefault(rec.topic, schema.name if schema else "")
            if not isinstance(times.get(rec.topic), list):
                times[rec.topic] = list(times.get(rec.topic, []))
        elif isinstance(rec, tuple):
            on_message(*rec)
        elif isinstance(rec, Metadata):
            data.metadata[rec.name] = dict(rec.metadata)

    def scan_chunk(raw: bytes, others: dict[int, Any]) -> None:
        """Route a checked chunk's records in order (messages parsed inline: the hot loop)."""
        nonlocal n_msgs, last_t
        end = len(raw)
        unpack = _MSG_REC.unpack_from
        get = routes.get
        pos = n = 0
        last = last_t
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
                    if t > last:
                        last = t
                    n += 1
                else:
                    n_msgs += n
                    last_t, n = last, 0
                    on_message(ch, t, raw[pos + 31 : nxt])  # a channel's first message
                    last = last_t
            elif pos in others:
                on_record(others[pos])
            pos = nxt
        n_msgs += n
        last_t = last

    if file.suffix == ".zstd":  # rosbag2 --compression-mode file: a zstd-compressed .mcap
        import zstandard

        try:
            with file.open("rb") as zf:
                fh: Any = io.BytesIO(zstandard.ZstdDecompressor().stream_reader(zf).read())
        except zstandard.ZstdError as exc:
            raise LogError(f"{file}: cannot decompress ({exc})") from None
    else:
        fh = file.open("rb", buffering=1 << 20)
    if fh.read(8) != b"\x89MCAP0\r\n":
        fh.close()
        raise LogError(f"{file}: not an MCAP file (bad magic bytes)")
    saw_footer = False
    try:
        for rec in _file_records(fh):
            if isinstance(rec, SimpleNamespace):
                try:
                    raw_chunk = _chunk_bytes(rec)
                    others = _check_chunk(raw_chunk)
                except Exception as exc:
                    data.warn(
                        f"corrupt chunk ({type(exc).__name__}: {exc}) holding messages from "
                        f"{rec.message_start_time / 1e9:.3f} s to {rec.message_end_time / 1e9:.3f} s: "
                        "skipped"
                    )
                    continue
                scan_chunk(raw_chunk, others)
            elif rec == "footer":
                saw_footer = True
            else:
                on_record(rec)
    except LogError:
        raise
    except Exception as exc:
        where = f"byte {fh.tell()}"
        data.warn(
            f"truncated or corrupt after {n_msgs} messages ({where}, last log time "
            f"{last_t / 1e9:.3f} s; {type(exc).__name__}): recovered what precedes the break"
        )
    finally:
        fh.close()
    if not saw_footer and not data.warnings:
        data.warn(f"no footer after {n_msgs} messages: recovered what precedes the break")


def _file_records(fh: Any) -> Iterable[Any]:
    """Top-level records after the magic: chunks (as namespaces, body unparsed), schemas,
    channels, metadata and "footer"; message indexes and summary records are skipped unread
    (a reader that parses them spends more time there than on the messages). Raises EOFError
    where the file ends inside a record."""
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Metadata, Schema

    head = struct.Struct("<BQ")
    chunk_head = struct.Struct("<QQQII")
    while True:
        h = fh.read(9)
        if not h:
            return
        if len(h) < 9:
            raise EOFError("file ends inside a record header")
        opcode, length = head.unpack(h)
        if opcode == Opcode.FOOTER:
            yield "footer"
            return
        if opcode in (Opcode.CHUNK, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, Opcode.MESSAGE):
            body = fh.read(length)
            if len(body) < length:
                raise EOFError(f"file ends inside a record of {length} bytes")
            if opcode == Opcode.CHUNK:
                t0, t1, size, crc, n = chunk_head.unpack_from(body, 0)
                comp = body[32 : 32 + n].decode()
                (n_rec,) = struct.unpack_from("<Q", body, 32 + n)
                a = 40 + n
                yield SimpleNamespace(message_start_time=t0, message_end_time=t1,
                                      uncompressed_size=size, uncompressed_crc=crc,
                                      compression=comp, data=body[a : a + n_rec])  # fmt: skip
            elif opcode == Opcode.MESSAGE:
                yield from _chunk_records(h + body)
            else:
                cls = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.METADATA: Metadata}
                yield cls[opcode].read(ReadDataStream(io.BytesIO(body)))
        else:
            fh.seek(length, io.SEEK_CUR)


def _checked(dec: Any, file: Path, topic: str) -> Any:
    def decode(d: bytes, t: int) -> Any:
        try:
            return dec(d)
        except Exception as exc:  # a single undecodable message is a broken log
            raise LogError(
                f"{file}: topic {topic}: cannot decode message at log time {t / 1e9:.6f} s: {exc}"
            ) from None

    return decode


def _chunk_bytes(chunk: Any) -> bytes:
    """A chunk's records, decompressed and CRC-checked (raises on any damage)."""
    if chunk.compression == "zstd":
        import zstandard

        raw = zstandard.ZstdDecompressor().decompress(chunk.data, chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame

        raw = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        raw = bytes(chunk.data)
    else:
        raise ValueError(f"unsupported compression {chunk.compression!r}")
    if len(raw) != chunk.uncompressed_size:
        raise ValueError("decompressed size differs from the chunk header")
    if chunk.uncompressed_crc and zlib.crc32(raw) != chunk.uncompressed_crc:
        raise ValueError("CRC mismatch")
    return raw


_MSG_REC = struct.Struct("<BQHIQ")  # opcode, length, channel id, sequence, log time
_REC_HEAD = struct.Struct("<BQ")  # opcode, length


def _check_chunk(raw: bytes) -> dict[int, Any]:
    """Check a decompressed chunk's record structure before any of it is used (a damaged chunk
    raises and is skipped whole); returns its schema and channel records, parsed, by offset."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Schema

    end = len(raw)
    unpack = _REC_HEAD.unpack_from
    others: dict[int, Any] = {}
    pos = 0
    while pos < end:
        if pos + 9 > end:
            raise ValueError("record header runs past the chunk's end")
        opcode, length = unpack(raw, pos)
        nxt = pos + 9 + length
        if nxt > end:
            raise ValueError("record runs past the chunk's end")
        if opcode == 0x05:
            if length < 22:
                raise ValueError("message record too short")
        elif opcode in (0x03, 0x04):  # schema, channel
            stream = ReadDataStream(io.BytesIO(raw[pos + 9 : nxt]))
            others[pos] = Channel.read(stream) if opcode == 0x04 else Schema.read(stream)
        pos = nxt
    return others


def _chunk_records(raw: bytes) -> Iterable[Any]:
    """Records inside a decompressed chunk; a broken record raises (the chunk is skipped).

    Message records (nearly all of them) are parsed with ``struct`` directly and yielded as
    (channel id, log time, payload view): the generic record reader costs more than decoding.
    """
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Schema

    view = memoryview(raw)
    end = len(raw)
    head = struct.Struct("<BQ")
    msg_head = struct.Struct("<HIQQ")
    pos = 0
    while pos < end:
        if pos + 9 > end:
            raise ValueError("record header runs past the chunk's end")
        opcode, length = head.unpack_from(view, pos)
        body = pos + 9
        if body + length > end:
            raise ValueError("record runs past the chunk's end")
        if opcode == Opcode.MESSAGE:
            if length < 22:
                raise ValueError("message record too short")
            ch, _, t_log, _ = msg_head.unpack_from(view, body)
            yield ch, t_log, view[body + 22 : body + length]
        elif opcode in (Opcode.CHANNEL, Opcode.SCHEMA):
            stream = ReadDataStream(io.BytesIO(bytes(view[body : body + length])))
            yield Channel.read(stream) if opcode == Opcode.CHANNEL else Schema.read(stream)
        pos = body + length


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
    from vinet_lightning.data.fastcdr import fast_decoder

    return fast_decoder(schema.name, dec)


def _typestore() -> Any:
    """ROS 2 Humble types plus this project's messages (for bags without definitions)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from vinet_lightning.msgs import MSGDEFS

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
        with AnyReader([path], default_typestore=_typestore()) as reader:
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
