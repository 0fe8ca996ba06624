"""``data prepare``: build the sample cache of some logs and summarise it per terrain and split.

The summary counts samples per terrain (with a patch, IMU-only), per split of each requested
split kind over a terrain catalog, the frames dropped per reason and the logs' warnings; it is a
table (``PrepareSummary.table``, written as JSON by the CLI) and its printed form (``text``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vinet_lightning.data.cache import build_cache
from vinet_lightning.data.splits import SPLITS, SplitSpec, assign_splits
from vinet_lightning.preprocess.settings import PrepConfig
from vinet_lightning.terrains import load_catalog

__all__ = ["PrepareSummary", "prepare"]

_EMPTY_INDEX = np.dtype([("t", "f8"), ("terrain", "U32"), ("img", "i8")])


@dataclass
class PrepareSummary:
    """What ``prepare`` built: the summary ``table`` (JSON-ready) and its printed ``text``."""

    table: dict
    text: str


def prepare(
    sources: Sequence[str],
    cfg: PrepConfig,
    *,
    terrains: str = "paper",
    splits: Sequence[str] | None = None,
    block_s: float = 10.0,
    guard_s: float = 3.0,
    seed: int = 0,
    skip_bad: bool = False,
    unlisted: str = "drop",
) -> PrepareSummary:
    """Preprocess every log of ``sources`` into the cache (only what changed) and summarise the
    samples over the catalog ``terrains`` and the split kinds ``splits`` (default: cls5 and
    cls11 for the paper catalog, known_unknown and all_known otherwise)."""
    catalog = load_catalog(terrains)
    paper = ["cls5", "cls11"] if catalog.name == "paper" else ["known_unknown", "all_known"]
    specs = [SplitSpec(n, block_s=block_s, guard_s=guard_s, seed=seed) for n in splits or paper]
    cs = build_cache(sources, cfg, skip_bad=skip_bad)
    idx = [np.load(e.dir / "index.npy") for e in cs.entries]
    index = np.concatenate(idx) if idx else np.zeros(0, dtype=_EMPTY_INDEX)
    log_id = (
        np.concatenate([np.full(len(a), i) for i, a in enumerate(idx)]) if idx else np.zeros(0, int)
    )
    terrain = index["terrain"].astype(str)
    cam = index["img"] >= 0  # the datamodule's default modality (both) splits camera samples
    table: dict = {
        "logs": len(cs.entries),
        "built": cs.built,
        "samples": len(index),
        "camera_samples": int(cam.sum()),
        "cache": str(cs.root),
        "fingerprint": cs.fingerprint,
        "splits": {},
        "catalog": catalog.to_dict(),
        "imu_only": dict(Counter(terrain[~cam].tolist())),
    }
    present = Counter(t for t in terrain.tolist() if t)
    lacking = catalog.lacking(present, unlisted, "pass --unlisted drop")
    table["not_in_catalog"] = lacking
    for spec in specs:
        sp = np.full(len(index), -1, dtype=np.int8)
        sp[cam] = assign_splits(log_id[cam], index["t"][cam], terrain[cam], spec, catalog)
        table["splits"][spec.name] = {
            s: dict(Counter(terrain[sp == code].tolist())) for s, code in SPLITS.items()
        }
    dropped: Counter = Counter()
    frames = 0
    warns = []
    for e in cs.entries:
        dropped.update(e.meta["dropped"])
        frames += e.meta["frames"]
        warns.extend(e.meta["warnings"])
    table.update(frames=frames, dropped=dict(dropped), warnings=warns)
    names = [t for t in catalog.terrains if t in present] + list(lacking)
    lines = [
        f"{len(cs.entries)} logs ({cs.built} built now), {len(index)} samples ({int(cam.sum())} "
        f"with a patch) from {frames} frames, cache {cs.root}",
        f"terrain catalog {catalog.name} ({catalog.source}); splits over samples with a patch; "
        "imu-only: samples of camera-less logs (IMU models)",
    ]
    width = max([16, *(len(n) + 2 for n in names)])
    hdr = f"{'terrain':<{width}}{'role':<9}{'patch':>7}{'imu-only':>9}" + "".join(
        f" | {spec.name} " + "".join(f"{s:>6}" for s in SPLITS) for spec in specs
    )
    lines += [hdr, "-" * len(hdr)]
    for n in names:
        row = (
            f"{n:<{width}}{catalog.role(n) or 'MISSING':<9}"
            f"{int((cam & (terrain == n)).sum()):>7}{int((~cam & (terrain == n)).sum()):>9}"
        )
        for spec in specs:
            c = table["splits"][spec.name]
            row += f" | {' ' * len(spec.name)} " + "".join(f"{c[s].get(n, 0):>6}" for s in SPLITS)
        lines.append(row)
    if lacking:
        lines.append(
            f"not in catalog {catalog.name!r} (left out of every split): "
            + ", ".join(f"{n} ({c})" for n, c in lacking.items())
        )
    lines.append(
        "dropped (frames, or IMU-only anchors): "
        + (", ".join(f"{k}: {v}" for k, v in sorted(dropped.items())) or "none")
    )
    lines += [f"warning: {w}" for w in warns[:20]]
    if len(warns) > 20:
        lines.append(f"... {len(warns) - 20} more warnings (see meta.json of each cache entry)")
    return PrepareSummary(table, "\n".join(lines))
