"""Train/val/test splits by contiguous time blocks per log (never neighbouring frames across).

``cls5``: train/val on the 5 known terrains, test on the 6 unknown ones (scored by navigation
label). ``cls11``: all 11 terrains, 7:3 train/test (val carved from train). Within each log,
samples are cut into blocks (a new block at a terrain change, a time gap, or every ``block_s``);
blocks, not samples, are assigned to splits, per terrain, with a seeded shuffle. Samples closer
than ``guard_s`` to a sample of another split in the same log are dropped (from the more
plentiful split), so frames and overlapping IMU windows never straddle two splits.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from vinet_lightning.data.labels import KNOWN_TERRAINS, TERRAINS, UNKNOWN_TERRAINS
from vinet_lightning.errors import ConfigError

__all__ = ["SPLITS", "TEST", "TRAIN", "VAL", "SplitSpec", "assign_splits", "time_blocks"]

TRAIN, VAL, TEST, NONE = 0, 1, 2, -1
SPLITS = {"train": TRAIN, "val": VAL, "test": TEST}


@dataclass(frozen=True)
class SplitSpec:
    """How samples are split (see module docstring); ``folds`` > 1 enables k-fold (fold = held
    out: val in cls5, test in cls11)."""

    name: str = "cls5"
    val_fraction: float = 0.15
    test_fraction: float = 0.3
    block_s: float = 10.0
    guard_s: float = 3.0
    folds: int = 0
    fold: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.name not in ("cls5", "cls11"):
            raise ConfigError(f"split: {self.name!r} is not one of 'cls5', 'cls11'")
        if self.folds > 1 and not 0 <= self.fold < self.folds:
            raise ConfigError(f"fold: {self.fold} not in [0, {self.folds})")
        if not (0 <= self.val_fraction < 1 and 0 < self.test_fraction < 1):
            raise ConfigError("need 0 <= val_fraction < 1 and 0 < test_fraction < 1")


def time_blocks(
    log_id: np.ndarray, t: np.ndarray, terrain: np.ndarray, block_s: float
) -> np.ndarray:
    """Block id per sample: contiguous in time within a log, one terrain, at most ``block_s``."""
    order = np.lexsort((t, log_id))
    block = np.empty(len(t), dtype=np.int64)
    b, start = -1, 0.0
    prev = None
    for i in order:
        key = (log_id[i], terrain[i])
        if prev is None or key != prev[0] or t[i] - start >= block_s or t[i] - prev[1] > block_s:
            b += 1
            start = t[i]
        block[i] = b
        prev = (key, t[i])
    return block


def _rng(seed: int, terrain: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(terrain.encode())])


def _take(blocks: np.ndarray, sizes: np.ndarray, frac: float, rng: np.random.Generator) -> set:
    """A shuffled set of blocks holding about ``frac`` of the samples (>= 1 block if 2+ exist).

    Blocks that would overshoot the target by more than half their size are passed over for
    later (smaller) ones; when every block is that large, the smallest is taken, so few-block
    terrains do not lose most of their samples to a held-out split.
    """
    if frac <= 0 or len(blocks) < 2:
        return set()
    perm = rng.permutation(len(blocks))
    target, acc, out = frac * sizes.sum(), 0, set()
    for k in perm:
        if acc + sizes[k] / 2 > target:
            continue
        out.add(int(blocks[k]))
        acc += sizes[k]
        if len(out) == len(blocks) - 1:
            break
    if not out:
        out.add(int(blocks[int(np.argmin(sizes))]))
    return out


def _folds(blocks: np.ndarray, sizes: np.ndarray, k: int, rng: np.random.Generator) -> dict:
    """Blocks dealt into k folds of similar sample counts (largest first, to the emptiest)."""
    perm = rng.permutation(len(blocks))
    order = perm[np.argsort(-sizes[perm], kind="stable")]
    load = np.zeros(k)
    out = {}
    for j in order:
        f = int(np.argmin(load))
        out[int(blocks[j])] = f
        load[f] += sizes[j]
    return out


def assign_splits(
    log_id: np.ndarray, t: np.ndarray, terrain: np.ndarray, spec: SplitSpec
) -> np.ndarray:
    """Split code per sample: TRAIN, VAL, TEST, or -1 (not used: other terrain, or guard)."""
    terrain = np.asarray(terrain).astype(str)
    split = np.full(len(t), NONE, dtype=np.int8)
    if len(t) == 0:
        return split
    block = time_blocks(log_id, t, terrain, spec.block_s)
    pool = set(KNOWN_TERRAINS) if spec.name == "cls5" else set(TERRAINS)
    if spec.name == "cls5":
        split[np.isin(terrain, list(UNKNOWN_TERRAINS))] = TEST
    held = VAL if spec.name == "cls5" else TEST
    for name in sorted(set(terrain.tolist()) & pool):
        rows = np.flatnonzero(terrain == name)
        blocks, sizes = np.unique(block[rows], return_counts=True)
        rng = _rng(spec.seed, name)
        if spec.folds > 1:
            fold_of = _folds(blocks, sizes, spec.folds, rng)
            out = {b for b, f in fold_of.items() if f == spec.fold}
        else:
            out = _take(
                blocks, sizes, spec.val_fraction if held == VAL else spec.test_fraction, rng
            )
        rest = np.array([b for b in blocks if b not in out])
        val = set()
        if held == TEST and len(rest):
            rest_sizes = np.array([sizes[list(blocks).index(b)] for b in rest])
            val = _take(rest, rest_sizes, spec.val_fraction, rng)
        for b in blocks:
            code = held if b in out else (VAL if b in val else TRAIN)
            split[rows[block[rows] == b]] = code
    return _guard(log_id, t, split, spec.guard_s)


def _guard(log_id: np.ndarray, t: np.ndarray, split: np.ndarray, guard_s: float) -> np.ndarray:
    """Drop samples within ``guard_s`` of a sample of a scarcer split in the same log.

    Scarcity order test > val > train (the split codes), so a boundary costs training samples
    rather than held-out ones.
    """
    if guard_s <= 0:
        return split
    out = split.copy()
    for lg in np.unique(log_id):
        rows = np.flatnonzero(log_id == lg)
        for code in (VAL, TEST):
            tc = np.sort(t[rows[split[rows] == code]])
            if len(tc) == 0:
                continue
            lower = rows[(split[rows] >= 0) & (split[rows] < code)]
            j = np.clip(np.searchsorted(tc, t[lower]), 1, max(len(tc) - 1, 1))
            near = np.minimum(np.abs(tc[np.minimum(j, len(tc) - 1)] - t[lower]),
                              np.abs(tc[j - 1] - t[lower]))  # fmt: skip
            out[lower[near < guard_s]] = NONE
    return out
