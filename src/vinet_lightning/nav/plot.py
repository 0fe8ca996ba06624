"""The course plot: terrain patches, the reference, the baselines and the adaptive run coloured by
its active controller (the paper's trajectory figure; the colours are the terrain catalog's)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.control.tracking import path_frame_errors
from vinet_lightning.nav.course import CourseResult
from vinet_lightning.sim.world import load_world
from vinet_lightning.terrains import TerrainCatalog, load_catalog

__all__ = ["plot_course"]


def plot_course(
    result: CourseResult,
    path: str | os.PathLike[str],
    seed: int | None = None,
    catalog: TerrainCatalog | None = None,
) -> Path:
    """One panel per reference (first seed unless given); written atomically as PNG. The active
    controller's colour is ``catalog``'s (default: the default catalog) for its terrain."""
    import matplotlib  # here, not at import: choosing the Agg backend is this function's business

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    cat = catalog or load_catalog()
    ctl_colors = {n: cat.color(n) for n in cat.known}
    world = load_world(result.course.world)
    refs = list(result.references)
    seed = result.runs[0].seed if seed is None else seed
    b = world.bounds
    ys = np.concatenate([result.references[r].y for r in refs])
    y0, y1 = max(b[2], ys.min() - 1.0), min(b[3], ys.max() + 1.0)
    gx, gy = np.meshgrid(np.linspace(b[0], b[1], 400), np.linspace(y0, y1, 120))
    idx = world.terrain_index_at(gx, gy)
    rgb = np.array([np.array(t.visual.colors[0]) / 255.0 for t in world.terrains])

    fig, axes = plt.subplots(
        2 * len(refs),
        1,
        figsize=(12, 4.2 * len(refs) + 0.6),
        squeeze=False,
        gridspec_kw={"height_ratios": [1.6, 1.0] * len(refs)},
    )
    for k, rname in enumerate(refs):
        ax, ax_err = axes[2 * k, 0], axes[2 * k + 1, 0]
        ax.imshow(
            0.35 + 0.65 * rgb[idx],
            origin="lower",
            extent=(b[0], b[1], y0, y1),
            interpolation="nearest",
        )
        ref = result.references[rname]
        ax.plot(ref.x, ref.y, "k--", lw=1.2, label="reference")
        for r in result.runs:
            if r.reference != rname or r.seed != seed:
                continue
            lat = 1e3 * path_frame_errors(r.t, r.xy, ref)[:, 1]
            if r.mode.startswith("baseline"):
                (line,) = ax.plot(r.xy[:, 0], r.xy[:, 1], lw=1.0, alpha=0.9, label=r.mode)
                ax_err.plot(r.xy[:, 0], lat, lw=0.9, color=line.get_color(), label=r.mode)
            elif "debounce" not in r.mode:
                n = min(len(r.active), len(r.xy))
                cols = [cat.color(a) for a in r.active[:n]]
                ax.scatter(r.xy[:n, 0], r.xy[:n, 1], c=cols, s=4, zorder=3)
                ax_err.plot(r.xy[:, 0], lat, "k", lw=1.4, label=r.mode)
                ax_err.scatter(r.xy[:n, 0], lat[:n], c=cols, s=3, zorder=3)
        ax.set_title(f"{result.course.name}: {rname} (seed {seed})", fontsize=9)
        ax.set_aspect("equal")
        ax.set_ylabel("y (m)")
        ax.set_xlim(b[0], b[1])
        handles, _ = ax.get_legend_handles_labels()
        handles += [
            Patch(color=0.35 + 0.65 * rgb[i], label=f"terrain: {n}")
            for i, n in enumerate(world.terrain_names)
        ]
        handles += [Patch(color=c, label=f"adaptive, active: {n}") for n, c in ctl_colors.items()]
        ax.legend(handles=handles, fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        for xb in sorted(
            {r.rect[0] for r in world.spec.regions if r.rect}
            | {r.rect[1] for r in world.spec.regions if r.rect}
        ):
            ax_err.axvline(xb, color="0.6", lw=0.6, ls=":")
        ax_err.axhline(0.0, color="0.3", lw=0.5)
        ax_err.set_xlim(b[0], b[1])
        ax_err.set_xlabel("x (m)")
        ax_err.set_ylabel("lateral error (mm)")
        ax_err.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path
