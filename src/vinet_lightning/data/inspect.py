"""What a log holds (topics, types, rates, gaps, duration) and a PNG contact sheet of its samples."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.data.reader import read_log
from vinet_lightning.data.settings import PrepConfig

__all__ = ["contact_sheet", "describe_log", "format_description"]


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


def contact_sheet(path: str | Path, cfg: PrepConfig, out: str | Path, n: int = 24) -> Path:
    """Preprocess one log and draw ``n`` evenly spaced samples: each patch above its IMU window
    (a_z, ω_z and both PWM channels), titled with time and terrain. Written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vinet_lightning.atomic import atomic_path
    from vinet_lightning.data.samples import process_log

    s = process_log(path, cfg)
    m = len(s.index)
    pick = np.unique(np.linspace(0, m - 1, min(n, m)).round().astype(int)) if m else []
    cols = 6
    rows = max(1, -(-len(pick) // cols))
    fig, axes = plt.subplots(2 * rows, cols, figsize=(2.2 * cols, 3.6 * rows),
                             gridspec_kw={"height_ratios": [2, 1] * rows}, squeeze=False)  # fmt: skip
    for ax in axes.ravel():
        ax.set_axis_off()
    tt = np.arange(cfg.window) / cfg.imu_rate_hz
    for k, i in enumerate(pick):
        r, c = 2 * (k // cols), k % cols
        ax = axes[r, c]
        row = s.index[i]
        if row["img"] >= 0:
            ax.imshow(s.images[row["img"]].transpose(1, 2, 0))
        ax.set_title(f"t={row['t'] - s.index['t'][0]:.1f}s {row['terrain']}", fontsize=7)
        ax2 = axes[r + 1, c]
        ax2.set_axis_on()
        w = s.imu[i]
        ax2.plot(tt, w[:, 2] - np.nanmean(w[:, 2]), lw=0.6, label="a_z-mean")
        ax2.plot(tt, w[:, 5], lw=0.6, label="ω_z")
        ax2.plot(tt, w[:, 6], lw=0.6, label="pwm L")
        ax2.plot(tt, w[:, 7], lw=0.6, label="pwm R")
        ax2.tick_params(labelsize=5)
        if k == 0:
            ax2.legend(fontsize=5, loc="upper right")
    dropped = ", ".join(f"{k} {v}" for k, v in sorted(s.dropped.items())) or "none"
    fig.suptitle(
        f"{Path(path).name}: {m} samples of {s.frames} frames; dropped: {dropped}", fontsize=8
    )
    fig.tight_layout()
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return out
