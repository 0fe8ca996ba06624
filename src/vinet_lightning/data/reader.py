"""Read ROS 2 logs robustly: bare .mcap files and rosbag2 directories, by path or glob.

MCAP files are read record by record (no reliance on the summary), so a file without footer
(a recorder killed mid-run) yields everything before the break, and a corrupt chunk is skipped;
both are reported as warnings naming file, byte offset and time. rosbag2 directories whose
storage is MCAP go through the same reader; sqlite3 bags and ROS 1 bags go through ``rosbags``.
"""

from __future__ import annotations

import glob
import io
import warnings
import zlib
from collections.abc import Collection, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vinet_lightning.errors import LogError

__all__ = ["LogData", "LogWarning", "find_logs", "log_files", "read_log"]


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
                    q
                    for q in sorted(p.rglob("*.mcap"))
                    if not any(b in q.parents for b in bags)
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


def _read_mcap(
    file: Path, data: LogData, topics: Collection[str] | None, decode: bool
) -> None:
    """Stream one MCAP file's records into ``data``, surviving truncation and bad chunks."""
    from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory

    if not file.is_file():
        raise LogError(f"{file}: no such file (listed in the rosbag2 metadata)")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Any] = {}
    factory = DecoderFactory()
    n_msgs = 0
    last_t = 0
    times = data.times
    messages = data.messages

    def on_message(rec: Message) -> None:
        nonlocal n_msgs, last_t
        ch = channels.get(rec.channel_id)
        if ch is None:
            data.warn(f"message on unknown channel id {rec.channel_id} at t={rec.log_time} skipped")
            return
        n_msgs += 1
        last_t = max(last_t, rec.log_time)
        times.setdefault(ch.topic, []).append(rec.log_time)
        if not decode or (topics is not None and ch.topic not in topics):
            return
        dec = decoders.get(ch.id)
        if dec is None:
            dec = _mcap_decoder(factory, file, ch, schemas.get(ch.schema_id))
            decoders[ch.id] = dec
        try:
            msg = dec(rec.data)
        except Exception as exc:  # a single undecodable message is a broken log
            raise LogError(
                f"{file}: topic {ch.topic}: cannot decode message at log time "
                f"{rec.log_time / 1e9:.6f} s as {data.types.get(ch.topic)}: {exc}"
            ) from None
        messages.setdefault(ch.topic, []).append((rec.log_time, msg))

    def on_record(rec: Any) -> None:
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
            schema = schemas.get(rec.schema_id)
            data.types.setdefault(rec.topic, schema.name if schema else "")
            times.setdefault(rec.topic, [])
        elif isinstance(rec, Message):
            on_message(rec)
        elif isinstance(rec, Metadata):
            data.metadata[rec.name] = dict(rec.metadata)

    fh = file.open("rb")
    if fh.read(8) != b"\x89MCAP0\r\n":
        fh.close()
        raise LogError(f"{file}: not an MCAP file (bad magic bytes)")
    fh.seek(0)
    reader = StreamReader(fh, emit_chunks=True, record_size_limit=2**31)
    saw_footer = False
    try:
        for rec in reader.records:
            if isinstance(rec, Chunk):
                try:
                    recs = list(_chunk_records(_chunk_bytes(rec)))
                except Exception as exc:
                    data.warn(
                        f"corrupt chunk ({type(exc).__name__}: {exc}) holding messages from "
                        f"{rec.message_start_time / 1e9:.3f} s to {rec.message_end_time / 1e9:.3f} s: "
                        "skipped"
                    )
                    continue
                for r in recs:
                    on_record(r)
            elif isinstance(rec, Footer):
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


def _chunk_records(raw: bytes) -> Iterable[Any]:
    """Records inside a decompressed chunk; a broken record raises (the chunk is skipped)."""
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Message, Schema

    stream = ReadDataStream(io.BytesIO(raw))
    end = len(raw)
    while stream.count < end:
        opcode = stream.read1()
        length = stream.read8()
        if stream.count + length > end:
            raise ValueError("record runs past the chunk's end")
        if opcode == Opcode.MESSAGE:
            yield Message.read(stream, length)
        elif opcode == Opcode.CHANNEL:
            yield Channel.read(stream)
        elif opcode == Opcode.SCHEMA:
            yield Schema.read(stream)
        else:
            stream.read(length)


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
    return dec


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


def _read_rosbags(
    path: Path, kind: str, topics: Collection[str] | None, decode: bool
) -> LogData:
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
