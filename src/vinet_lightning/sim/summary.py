"""Summaries of what the simulator wrote: per log, its metadata and message counts per topic."""

from __future__ import annotations

import json
import os
from pathlib import Path

from vinet_lightning.errors import LogError

__all__ = ["format_summary", "summarize", "summarize_log"]


def summarize_log(path: str | os.PathLike[str]) -> dict:
    """Metadata record ``vinet_sim``, duration and message count per topic of one MCAP log."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such log")
    try:
        with path.open("rb") as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
            meta = {}
            for m in reader.iter_metadata():
                if m.name == "vinet_sim":
                    meta = dict(m.metadata)
    except (McapError, OSError, ValueError) as exc:
        raise LogError(f"{path}: not a readable MCAP log ({exc})") from None
    if summary is None or summary.statistics is None:
        raise LogError(f"{path}: MCAP log without a summary section (truncated?)")
    st = summary.statistics
    counts = {summary.channels[cid].topic: n for cid, n in st.channel_message_counts.items()}
    return {
        "path": str(path),
        "meta": meta,
        "counts": dict(sorted(counts.items())),
        "duration_s": (st.message_end_time - st.message_start_time) / 1e9,
        "frames": counts.get("/camera/image/compressed", 0),
    }


def summarize(target: str | os.PathLike[str]) -> dict:
    """Summarise a dataset folder (with dataset.json), a folder of logs, or one log."""
    target = Path(target)
    if target.is_file():
        return {"root": str(target.parent), "logs": [summarize_log(target)]}
    if not target.is_dir():
        raise LogError(f"{target}: no such dataset folder or log")
    manifest = target / "dataset.json"
    if manifest.is_file():
        try:
            entries = json.loads(manifest.read_text())["logs"]
        except (ValueError, KeyError) as exc:
            raise LogError(f"{manifest}: not a dataset manifest ({exc})") from None
        paths = [target / e["path"] for e in entries]
    else:
        paths = sorted(target.rglob("*.mcap"))
        if not paths:
            raise LogError(f"{target}: no dataset.json and no .mcap logs inside")
    return {"root": str(target), "logs": [summarize_log(p) for p in paths]}


def format_summary(s: dict) -> str:
    """A human-readable table: one line per log, then totals per kind, terrain and topic."""
    lines = [f"{'log':48s} {'kind':11s} {'terrains':34s} {'dur s':>7s} {'frames':>6s}"]
    root = Path(s["root"])
    by_kind: dict[str, list[float]] = {}
    frames_by_terrain: dict[str, int] = {}
    topics: dict[str, int] = {}
    for log in s["logs"]:
        m = log["meta"]
        rel = os.path.relpath(log["path"], root)
        kind = m.get("kind", "?")
        lines.append(
            f"{rel:48s} {kind:11s} {m.get('terrains', '?')[:34]:34s} "
            f"{log['duration_s']:7.1f} {log['frames']:6d}"
        )
        k = by_kind.setdefault(kind, [0, 0.0, 0])
        k[0] += 1
        k[1] += log["duration_s"]
        k[2] += log["frames"]
        terr = m.get("terrains", "")
        if "," not in terr and log["frames"]:
            frames_by_terrain[terr] = frames_by_terrain.get(terr, 0) + log["frames"]
        for t, n in log["counts"].items():
            topics[t] = topics.get(t, 0) + n
    lines.append("")
    for kind, (n, dur, fr) in sorted(by_kind.items()):
        lines.append(f"{kind}: {n} logs, {dur:.1f} s, {fr} camera frames")
    if frames_by_terrain:
        lines.append(
            "frames per terrain (single-terrain logs): "
            + ", ".join(f"{t} {n}" for t, n in sorted(frames_by_terrain.items()))
        )
    lines.append("messages per topic: " + ", ".join(f"{t} {n}" for t, n in sorted(topics.items())))
    return "\n".join(lines)
