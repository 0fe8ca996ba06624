"""What a log holds: topics, types, rates, gaps, duration, metadata and warnings."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.logs.reader import read_log

__all__ = ["describe_log", "format_description"]


def describe_log(path: str | Path) -> dict[str, Any]:
    """Per topic: type, messages, rate (Hz, from the median interval), max gap and gaps longer
    than 3 median intervals; plus duration, metadata and warnings of the log."""
    log = read_log(path, decode=False)
    topics = {}
    starts, ends = [], []
    for topic, t in sorted(log.times.items()):
        t = np.sort(t) * 1e-9
        row: dict[str, Any] = {"type": log.types.get(topic, ""), "messages": len(t)}
        if len(t) >= 2:
            dt = np.diff(t)
            med = float(np.median(dt))
            row.update(
                rate_hz=1 / med if med > 0 else float("inf"),
                max_gap_s=float(dt.max()),
                gaps=int((dt > 3 * med).sum()) if med > 0 else 0,
                backwards=int((np.diff(log.times[topic]) < 0).sum()),
            )
        if len(t):
            starts.append(t[0])
            ends.append(t[-1])
        topics[topic] = row
    return {
        "path": str(log.path),
        "kind": log.kind,
        "start_s": min(starts) if starts else None,
        "duration_s": (max(ends) - min(starts)) if starts else 0.0,
        "topics": topics,
        "metadata": {k: v for k, v in log.metadata.items() if k != "rosbag2"},
        "warnings": log.warnings,
    }


def format_description(d: dict[str, Any]) -> str:
    """A readable table of :func:`describe_log`'s result."""
    lines = [f"{d['path']}  ({d['kind']}, {d['duration_s']:.1f} s)"]
    w = max([len(t) for t in d["topics"]] + [5])
    lines.append(
        f"  {'topic':<{w}}  {'type':<34} {'msgs':>7} {'rate Hz':>8} {'max gap s':>9} {'gaps':>5}"
    )
    for topic, r in d["topics"].items():
        rate = f"{r['rate_hz']:.1f}" if "rate_hz" in r else "-"
        gap = f"{r['max_gap_s']:.3f}" if "max_gap_s" in r else "-"
        lines.append(
            f"  {topic:<{w}}  {r['type']:<34} {r['messages']:>7} {rate:>8} {gap:>9} "
            f"{r.get('gaps', 0):>5}"
            + (f"  ({r['backwards']} backwards)" if r.get("backwards") else "")
        )
    for name, rec in d["metadata"].items():
        lines.append(f"  metadata {name}: " + ", ".join(f"{k}={v}" for k, v in rec.items()))
    lines.extend(f"  warning: {w}" for w in d["warnings"])
    return "\n".join(lines)
