"""A PNG contact sheet of one log's samples: each patch above its IMU+PWM window."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.preprocess.samples import process_log
from vinet_lightning.preprocess.settings import PrepConfig

__all__ = ["contact_sheet"]


def contact_sheet(path: str | Path, cfg: PrepConfig, out: str | Path, n: int = 24) -> Path:
    """Preprocess one log and draw ``n`` evenly spaced samples: each patch above its IMU window
    (a_z, ω_z and both PWM channels), titled with time and terrain. Written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = process_log(path, cfg)
    m = len(s.index)
    pick = np.unique(np.linspace(0, m - 1, min(n, m)).round().astype(int)) if m else []
    cols = 6
    rows = max(1, -(-len(pick) // cols))
    fig, axes = plt.subplots(
        2 * rows,
        cols,
        figsize=(2.2 * cols, 3.6 * rows),
        gridspec_kw={"height_ratios": [2, 1] * rows},
        squeeze=False,
    )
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
