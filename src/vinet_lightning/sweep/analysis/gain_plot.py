"""The fusion gain G against rho with 95 % intervals, one panel per catalog (the coupling
study's figure: gain.png of coupling_gain.py, frozen_gain.png of frozen.py)."""

from __future__ import annotations

import math
from pathlib import Path

from vinet_lightning.sweep.analysis.verdicts import rho_of

__all__ = ["plot_gain"]


def plot_gain(series: dict[str, dict[str, dict | None]], path: Path, title: str) -> None:
    """G against rho with 95 % intervals; one panel per catalog (the part of a series name
    before ``": "``), one colour per fusion (the rest of the name, the same colour in every
    panel); authored and permuted as points left of rho 0; the legend below the panels."""
    import matplotlib  # after parsing: --help needs no matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels: dict[str, dict[str, dict]] = {}
    for name, conds in series.items():
        cat, sep, fusion = name.partition(": ")
        panels.setdefault(cat if sep else "", {})[fusion if sep else name] = conds
    fusions = list(dict.fromkeys(f for p in panels.values() for f in p))
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(1.0 + 3.6 * n, 3.6), sharey=True, squeeze=False)
    drawn = False
    for ax, (cat, members) in zip(axes[0], panels.items()):
        for fusion, conds in members.items():
            k = fusions.index(fusion)
            color = f"C{k}"
            line = []
            for c, g in conds.items():
                if not g:
                    continue
                ci = g["ci95"] if math.isfinite(g["ci95"]) else 0.0
                rho = rho_of(c)
                x = rho if rho is not None else (-0.25 if "permuted" in c else -0.15)
                x += 0.02 * k  # fusions side by side
                ax.errorbar([x], [g["mean"]], yerr=[ci], fmt="o", color=color, capsize=3)
                if rho is not None:
                    line.append((x, g["mean"]))
                else:
                    ax.annotate(
                        "perm." if "permuted" in c else "auth.",
                        (x, g["mean"]),
                        textcoords="offset points",
                        xytext=(3, 3),
                        fontsize=7,
                        color=color,
                    )
                drawn = True
            if line:
                xs, ys = zip(*sorted(line))
                ax.plot(xs, ys, "-", color=color, lw=1)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xlabel("rho (left: authored / permuted)", fontsize=8)
        if cat:
            ax.set_title(f"catalog {cat}", fontsize=8)
    if not drawn:
        plt.close(fig)
        return
    axes[0][0].set_ylabel("G = acc(fusion) - max(IMU, image)", fontsize=8)
    handles = [plt.Line2D([], [], color=f"C{k}", marker="o", lw=1) for k in range(len(fusions))]
    fig.legend(handles, fusions, loc="lower center", ncol=min(len(fusions), 2), fontsize=7)
    fig.suptitle(title, fontsize=9)
    rows = math.ceil(len(fusions) / 2)
    fig.tight_layout(rect=(0, 0.06 + 0.05 * rows, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
