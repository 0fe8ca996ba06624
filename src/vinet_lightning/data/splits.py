"""Train/val/test splits of a terrain catalog's samples, as configuration.

Kinds (``SplitSpec.name``), over a :class:`~vinet_lightning.terrains.TerrainCatalog`:

- ``known_unknown``: train/val on the catalog's ``known`` terrains (the classes), test on its
  ``unknown`` terrains, scored by navigation label. The paper's ``cls5`` is the ``paper`` catalog
  with this split (``cls5`` is accepted as its name).
- ``all_known``: every classified terrain (known + unknown) is a class, split train/val/test
  (test_fraction held out, val carved from the rest). The paper's ``cls11``.
- ``by_log``: the classes of ``all_known``, but whole logs are held out (grouped, stratified by
  terrain): the accuracy to expect on a new run, free of leakage between neighbouring time blocks
  of one log.

For the first two, samples are cut into blocks within each log (a new block at a terrain change,
a time gap, or every ``block_s``); blocks, not samples, are assigned to splits, per terrain, with a
seeded shuffle. Samples closer than ``guard_s`` to a sample of another split in the same log are
dropped (from the more plentiful split), so frames and overlapping IMU windows never straddle two
splits. ``folds`` > 1 turns the held-out part into fold ``fold`` of a k-fold partition (val in
``known_unknown``, test otherwise). Navigation-only terrains and terrains the catalog lacks are
never in a split. ``by_log`` also nests: ``inner_folds`` > 1 splits only the training logs (train
+ val) of outer fold ``fold`` of ``folds``, into ``inner_folds`` folds with inner fold
``inner_fold`` as the test set; the outer fold's test logs are in no split (model selection on
inner folds never reads them).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace

import numpy as np

from vinet_lightning.errors import ConfigError
from vinet_lightning.terrains import TerrainCatalog, load_catalog

__all__ = [
    "SPLITS",
    "SPLIT_KINDS",
    "TEST",
    "TRAIN",
    "VAL",
    "SplitSpec",
    "assign_splits",
    "time_blocks",
]

TRAIN, VAL, TEST, NONE = 0, 1, 2, -1
SPLITS = {"train": TRAIN, "val": VAL, "test": TEST}
#: split kinds, and the paper's names of two of them
SPLIT_KINDS = ("known_unknown", "all_known", "by_log")
PAPER_SPLITS = {"cls5": "known_unknown", "cls11": "all_known"}


@dataclass(frozen=True)
class SplitSpec:
    """How samples are split (see module docstring)."""

    name: str = "known_unknown"
    val_fraction: float = 0.15
    test_fraction: float = 0.3
    block_s: float = 10.0
    guard_s: float = 3.0
    folds: int = 0
    fold: int = 0
    seed: int = 0
    inner_folds: int = 0
    inner_fold: int = 0

    def __post_init__(self) -> None:
        if self.name not in SPLIT_KINDS and self.name not in PAPER_SPLITS:
            raise ConfigError(
                f"split: {self.name!r} is not one of {', '.join(SPLIT_KINDS)} (or the paper's "
                "cls5 = known_unknown, cls11 = all_known)"
            )
        if self.folds > 1 and not 0 <= self.fold < self.folds:
            raise ConfigError(f"fold: {self.fold} not in [0, {self.folds})")
        if self.inner_folds > 1:
            if self.kind != "by_log" or self.folds < 2:
                raise ConfigError(
                    f"inner_folds: {self.inner_folds} needs split by_log with folds > 1 (the "
                    f"outer folds whose training logs it splits), not split {self.name} with "
                    f"folds {self.folds}"
                )
            if not 0 <= self.inner_fold < self.inner_folds:
                raise ConfigError(f"inner_fold: {self.inner_fold} not in [0, {self.inner_folds})")
        if not (0 <= self.val_fraction < 1 and 0 < self.test_fraction < 1):
            raise ConfigError("need 0 <= val_fraction < 1 and 0 < test_fraction < 1")

    @property
    def kind(self) -> str:
        """``known_unknown``, ``all_known`` or ``by_log`` (``cls5``/``cls11`` resolved)."""
        return PAPER_SPLITS.get(self.name, self.name)

    def classes(self, catalog: TerrainCatalog) -> tuple[str, ...]:
        """The class names of this split over ``catalog``."""
        return catalog.known if self.kind == "known_unknown" else catalog.classified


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
    log_id: np.ndarray,
    t: np.ndarray,
    terrain: np.ndarray,
    spec: SplitSpec,
    catalog: TerrainCatalog | str | None = None,
) -> np.ndarray:
    """Split code per sample: TRAIN, VAL, TEST, or -1 (not used: not a class or test terrain
    of the split, or guard). ``catalog`` defaults to the paper's."""
    cat = load_catalog(catalog)
    terrain = np.asarray(terrain).astype(str)
    split = np.full(len(t), NONE, dtype=np.int8)
    if len(t) == 0:
        return split
    if spec.kind == "by_log":
        return _by_log(log_id, terrain, spec, cat)
    block = time_blocks(log_id, t, terrain, spec.block_s)
    known_unknown = spec.kind == "known_unknown"
    pool = set(spec.classes(cat))
    if known_unknown:
        split[np.isin(terrain, list(cat.unknown))] = TEST
    held = VAL if known_unknown else TEST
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


def _by_log(
    log_id: np.ndarray, terrain: np.ndarray, spec: SplitSpec, cat: TerrainCatalog
) -> np.ndarray:
    """Whole logs to test / val / train, stratified by terrain (greedy, largest log first).

    Each log goes to the part whose per-terrain sample counts lag their target most (relative to
    the terrain's total); with ``folds`` > 1 the logs are dealt into k folds that way first and
    fold ``fold`` is the test set. Val is then carved from the remaining logs the same way. With
    ``inner_folds`` > 1 the train + val logs of that outer split are split again the same way
    (``inner_fold`` of ``inner_folds`` as test); the outer test logs get no split.
    """
    if spec.inner_folds > 1:
        outer = _by_log(log_id, terrain, replace(spec, inner_folds=0, inner_fold=0), cat)
        inner = replace(spec, folds=spec.inner_folds, fold=spec.inner_fold, inner_folds=0)
        split = np.full(len(terrain), NONE, dtype=np.int8)
        rows = np.flatnonzero((outer == TRAIN) | (outer == VAL))
        split[rows] = _by_log(log_id[rows], terrain[rows], inner, cat)
        return split
    classes = list(spec.classes(cat))
    use = np.isin(terrain, classes)
    split = np.full(len(terrain), NONE, dtype=np.int8)
    logs = np.unique(log_id[use])
    if len(logs) == 0:
        return split
    counts = np.zeros((len(logs), len(classes)))
    pos = {c: i for i, c in enumerate(classes)}
    where = {lg: k for k, lg in enumerate(logs)}
    for lg, name in zip(log_id[use], terrain[use]):
        counts[where[lg], pos[name]] += 1
    rng = np.random.default_rng([spec.seed, 0x10C])
    if spec.folds > 1:
        fold_of = _deal(counts, np.full(spec.folds, 1.0 / spec.folds), rng)
        test = fold_of == spec.fold
    else:
        test = _deal(counts, np.array([spec.test_fraction, 1 - spec.test_fraction]), rng) == 0
    part = np.where(test, TEST, TRAIN)
    rest = np.flatnonzero(~test)
    if spec.val_fraction > 0 and len(rest) > 1:
        v = _deal(counts[rest], np.array([spec.val_fraction, 1 - spec.val_fraction]), rng) == 0
        part[rest[v]] = VAL
    code = {lg: part[k] for k, lg in enumerate(logs)}
    rows = np.flatnonzero(use)
    split[rows] = [code[lg] for lg in log_id[rows]]
    return split


def _deal(counts: np.ndarray, target: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Part index per group (row of ``counts``: samples per class) for parts of ``target``
    fractions: largest group first, each to the part where it most reduces the squared error of
    the per-class fractions, a part still empty of a class counting as an extra error (so each
    part gets a group of a class before any part gets its second, where there are enough)."""
    total = np.maximum(counts.sum(0), 1)
    load = np.zeros((len(target), counts.shape[1]))
    perm = rng.permutation(len(counts))
    order = perm[np.argsort(-counts[perm].sum(1), kind="stable")]
    out = np.zeros(len(counts), dtype=np.int64)

    def cost(ld: np.ndarray, tot: np.ndarray) -> np.ndarray:
        frac = ld / tot
        return ((frac - target[:, None]) ** 2 + 0.5 * (ld == 0) * (target[:, None] > 0)).sum(1)

    for g in order:
        has = counts[g] > 0
        before = cost(load[:, has], total[has])
        after = cost(load[:, has] + counts[g][has], total[has])
        p = int(np.argmin(after - before - 1e-9 * target))  # ties: the largest part
        out[g] = p
        load[p] += counts[g]
    return out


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
            near = np.minimum(
                np.abs(tc[np.minimum(j, len(tc) - 1)] - t[lower]), np.abs(tc[j - 1] - t[lower])
            )
            out[lower[near < guard_s]] = NONE
    return out
