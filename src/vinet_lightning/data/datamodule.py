"""VINetDataModule: cached samples → split, labelled, normalised dict batches (batch contract).

Batches: ``image`` uint8 (B,3,P,P) RGB (the network converts it on its device); ``imu`` float32 (B,D,C) normalised with
train-split statistics (C = 6 IMU, or 6 + k with the topic map's k ``pwm_fields``: 8 with
pwm_left, pwm_right by default); ``label`` int64 (semantic
index among ``class_names`` for train/val; in the ``known_unknown`` (``cls5``) test split the
navigation label);
``semantic`` int64 (index into ``terrain_names``); ``index`` int64 (global row: position in the
concatenation of the cache entries' indexes, in ``self.entries`` order).
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
from torch.utils.data import DataLoader

from vinet_lightning.data.augment import Augment
from vinet_lightning.data.cache import CacheSet, build_cache
from vinet_lightning.data.dataset import CachedBatches, VINetLoader, batch_sampler
from vinet_lightning.data.labels import LabelTable, load_label_table
from vinet_lightning.data.splits import SPLITS, TEST, TRAIN, VAL, SplitSpec, assign_splits
from vinet_lightning.errors import ConfigError
from vinet_lightning.preprocess.settings import load_prep_config, settings_diff
from vinet_lightning.terrains import DEFAULT_CATALOG, TerrainCatalog, load_catalog

__all__ = ["VINetDataModule"]


class VINetDataModule(L.LightningDataModule):
    """Lightning datamodule over the sample cache of a set of logs (see module docstring)."""

    def __init__(
        self,
        sources: list[str] | str = "out/sim_demo",
        terrains: str = DEFAULT_CATALOG,
        split: str = "known_unknown",
        label_table: str | None = None,
        topics: str | None = None,
        sidecar: str | None = None,
        unlisted: str = "error",
        modality: str = "both",
        imu_channels: int = 8,
        batch_size: int = 128,
        num_workers: int = 2,
        prep_config: str | None = None,
        cache_dir: str | None = None,
        pairing: str | None = None,
        val_fraction: float = 0.15,
        test_fraction: float = 0.3,
        block_s: float = 10.0,
        guard_s: float = 3.0,
        folds: int = 0,
        fold: int = 0,
        inner_folds: int = 0,
        inner_fold: int = 0,
        seed: int = 0,
        augment: bool = False,
        drop_last: bool = False,
        prepare_workers: int | None = None,
    ) -> None:
        """Args:
        sources: logs: .mcap files, rosbag2 dirs, folders or globs.
        terrains: terrain catalog, a name in conf/terrains/ or a YAML path (classes, known and
            unknown terrains; ``paper`` is the paper's benchmark).
        split: ``known_unknown`` (paper: ``cls5``), ``all_known`` (``cls11``) or ``by_log``
            (whole logs held out); see ``data.splits``.
        label_table: conf/labels/<name>.yaml or a path: navigation labels of the unknown
            terrains (needed by ``known_unknown`` when the logs hold unknown terrains; default
            ``paper`` for the paper catalog).
        topics: topic map (conf/data/topics/<name>.yaml or a path) of the logs.
        sidecar: YAML/CSV mapping logs (and time ranges) to terrains, for logs without labels.
        unlisted: terrains in the logs that the catalog lacks: ``error`` (refuse, listing them
            with counts) or ``drop`` (leave their samples out, reported).
        modality: ``both``, ``image`` or ``imu`` (imu keeps camera-less logs' samples).
        imu_channels: 6 (IMU) or 6 + k: IMU and the first k actuation channels (the topic
            map's ``pwm_fields``; 8 = IMU + 2 PWM by default; samples of logs without them are
            skipped).
        prep_config: preprocessing YAML (default conf/data/default.yaml); cache_dir, pairing
        (``nearest``/``same_time``) override it. val/test_fraction, block_s, guard_s, folds, fold,
        seed, inner_folds, inner_fold (by_log: inner folds of an outer fold's training logs):
        see ``splits.SplitSpec``. augment: train-time augmentations (never on val/test).
        """
        super().__init__()
        if modality not in ("both", "image", "imu"):
            raise ConfigError(f"modality: {modality!r} is not one of 'both', 'image', 'imu'")
        if imu_channels < 6:
            raise ConfigError(
                f"imu_channels: {imu_channels} must be 6 (IMU) or 6 + k (IMU + k actuation "
                "channels of the topic map's pwm_fields, e.g. 8)"
            )
        if unlisted not in ("error", "drop"):
            raise ConfigError(f"unlisted: {unlisted!r} is not one of 'error', 'drop'")
        self.catalog: TerrainCatalog = load_catalog(terrains)
        self.unlisted = unlisted
        self.sources = [sources] if isinstance(sources, str) else list(sources)
        self.spec = SplitSpec(
            split,
            val_fraction,
            test_fraction,
            block_s,
            guard_s,
            folds,
            fold,
            seed,
            inner_folds,
            inner_fold,
        )
        if label_table is None and self.catalog.name == DEFAULT_CATALOG:
            label_table = "paper"  # the paper's transcribed table for the paper's catalog
        self.label_table = label_table
        self.modality = modality
        self.imu_channels = imu_channels
        self.batch_size, self.num_workers = batch_size, num_workers
        self.drop_last, self.augment = drop_last, augment
        over: dict[str, Any] = {}
        if cache_dir:
            over["cache_dir"] = cache_dir
        if pairing:
            over["pairing"] = {"mode": pairing}
        if prepare_workers:
            over["workers"] = prepare_workers
        if topics:
            over["topics"] = topics
        if sidecar:
            over["labels"] = {"sidecar": sidecar}
        self.prep = load_prep_config(prep_config, **over)
        self.seed = seed
        self._restored: dict[str, Any] | None = None
        self.cache: CacheSet | None = None
        self.class_names: list[str] = []
        self.terrain_names: list[str] = []
        self.imu_mean: list[float] = []
        self.imu_std: list[float] = []
        self.fingerprint = ""
        self.split_rows: dict[str, np.ndarray] = {}
        self.skipped: dict[str, int] = {}

    @property
    def num_classes(self) -> int:
        """Number of target classes (the catalog's known terrains, or all it classifies)."""
        return len(self.class_names)

    def prepare_data(self) -> None:
        """Build missing cache entries (rank 0 only under DDP)."""
        build_cache(self.sources, self.prep, progress=True)

    def setup(self, stage: str | None = None) -> None:
        """Load the cache index, label, split, compute normalisation (idempotent)."""
        if self.cache is not None:
            return
        cs = build_cache(self.sources, self.prep, progress=False)
        self.cache = cs
        self.entries = cs.entries
        idx = [np.load(e.dir / "index.npy") for e in cs.entries]
        index = np.concatenate(idx) if idx else np.zeros(0)
        log_id = (
            np.concatenate([np.full(len(a), i) for i, a in enumerate(idx)])
            if idx
            else np.zeros(0, int)
        )
        terrain = index["terrain"].astype(str) if len(index) else np.zeros(0, str)
        cat = self.catalog
        lacking = self._check_terrains(terrain)
        self.terrain_names = list(cat.terrains) + lacking
        tpos = {n: i for i, n in enumerate(self.terrain_names)}
        semantic = np.array([tpos.get(n, -1) for n in terrain], dtype=np.int64)
        usable = np.ones(len(index), dtype=bool)
        if self.modality in ("both", "image"):
            self.skipped["no_image"] = int((index["img"] < 0).sum())
            usable &= index["img"] >= 0
        stored = self._stored_channels(cs)
        if self.modality != "image" and self.imu_channels > stored:
            raise ConfigError(
                f"imu_channels: {self.imu_channels}, but the cache holds {stored} channels (6 IMU "
                f"+ {stored - 6} of the topic map's pwm_fields {list(self.prep_topics.pwm_fields)})"
                "; lower imu_channels or add pwm_fields in the topic map"
            )
        if self.modality != "image" and self.imu_channels > 6:
            self.skipped["no_pwm"] = int((usable & ~index["has_pwm"]).sum())
            usable &= index["has_pwm"]
        if lacking:
            self.skipped["not_in_catalog"] = int((usable & np.isin(terrain, lacking)).sum())
        self.fingerprint = cs.fingerprint
        if (
            self._restored
            and self._restored.get("fingerprint") == self.fingerprint
            and (self._restored.get("catalog", cat.to_dict()) == cat.to_dict())
        ):
            split = np.full(len(index), -1, dtype=np.int8)
            for name, rows in self._restored["split"].items():
                split[np.asarray(rows, dtype=np.int64)] = SPLITS[name]
        else:
            if self._restored:
                diff = settings_diff(self._restored.get("prep") or {}, self.prep.resolved())
                why = (
                    f" (preprocessing differs: {', '.join(diff)})"
                    if self._restored.get("prep") and diff
                    else ""
                )
                warnings.warn(
                    f"restored datamodule state is for another cache{why}; split recomputed",
                    stacklevel=2,
                )
            split = np.full(len(index), -1, dtype=np.int8)
            rows = np.flatnonzero(usable)
            split[rows] = assign_splits(
                log_id[rows], index["t"][rows], terrain[rows], self.spec, cat
            )
        self.class_names = list(self.spec.classes(cat))
        table = self._label_table(set(terrain[split == TEST].tolist()))
        self._table = table
        labels = np.full(len(index), -1, dtype=np.int64)
        if self.spec.kind == "known_unknown":
            pos = {n: i for i, n in enumerate(self.class_names)}
            tv = np.flatnonzero((split == TRAIN) | (split == VAL))
            labels[tv] = [pos[n] for n in terrain[tv]]
            for n in np.unique(terrain[split == TEST]):
                first = np.flatnonzero((split == TEST) & (terrain == n))[0]
                where = (
                    f"first sample: {cs.entries[log_id[first]].log} at t={index['t'][first]:.3f} s"
                )
                labels[(split == TEST) & (terrain == n)] = table.nav_index(str(n), where)
        else:
            used = split >= 0
            labels[used] = semantic[used]
        self.split_rows = {name: np.flatnonzero(split == code) for name, code in SPLITS.items()}
        if len(self.split_rows["train"]) == 0 and stage in (None, "fit"):
            raise ConfigError(
                f"split {self.spec.name}: no training samples in {self.sources} "
                f"(terrains found: {sorted(set(terrain.tolist())) or 'none'}; modality "
                f"{self.modality}, imu_channels {self.imu_channels})"
            )
        if self._restored and self._restored.get("imu_mean"):
            mean = np.asarray(self._restored["imu_mean"], dtype=np.float64)
            std = np.asarray(self._restored["imu_std"], dtype=np.float64)
        else:
            mean, std = self._imu_stats(self.split_rows["train"], cs)
        self.imu_mean = [float(x) for x in mean[: self.imu_channels]]
        self.imu_std = [float(x) for x in std[: self.imu_channels]]
        self._labels, self._semantic = labels, semantic
        self._index = index

    def _check_terrains(self, terrain: np.ndarray) -> list[str]:
        """Terrains in the logs that the catalog lacks: refused (``unlisted: error``, listed
        with their sample counts) or returned, sorted, to be left out (``unlisted: drop``)."""
        names, counts = np.unique(terrain, return_counts=True)
        lacking = self.catalog.lacking(
            dict(zip(names.tolist(), counts.tolist())),
            self.unlisted,
            "leave their samples out with --data.init_args.unlisted drop",
        )
        if lacking:
            warnings.warn(
                f"terrain catalog {self.catalog.name!r}: left out samples of terrains it lacks: "
                + ", ".join(f"{n} ({c})" for n, c in sorted(lacking.items())),
                stacklevel=3,
            )
        return sorted(lacking)

    def _label_table(self, test_terrains: set[str]) -> LabelTable | None:
        """The navigation-label table, checked against the catalog (None when not needed)."""
        name = self.label_table
        unknown_here = sorted(test_terrains & set(self.catalog.unknown))
        if name is None:
            if self.spec.kind == "known_unknown" and unknown_here:
                raise ConfigError(
                    f"split known_unknown: the unknown terrains {', '.join(unknown_here)} of "
                    f"catalog {self.catalog.name!r} need navigation labels; pass "
                    "--data.init_args.label_table (conf/labels/<name>.yaml or a path; `python -m "
                    "vinet_lightning.nav label` writes one)"
                )
            return None
        table = load_label_table(name)
        where = table.source_path or f"label table {name!r}"
        if list(table.classes) != list(self.catalog.known):
            raise ConfigError(
                f"{where}: classes {list(table.classes)} are not the known terrains of catalog "
                f"{self.catalog.name!r} ({self.catalog.source}), {list(self.catalog.known)} in "
                "that order; use a label table written for this catalog"
            )
        stray = sorted(set(table.labels) - set(self.catalog.terrains))
        if stray:
            raise ConfigError(
                f"{where}: labels for terrain(s) {', '.join(stray)} that catalog "
                f"{self.catalog.name!r} ({self.catalog.source}) lacks; remove them or use "
                "the catalog they belong to"
            )
        return table

    @property
    def label_map(self) -> dict[str, str]:
        """Navigation class of each labelled terrain (the label table's map; after setup)."""
        table = getattr(self, "_table", None)
        return dict(table.labels) if table is not None else {c: c for c in self.class_names}

    @property
    def prep_topics(self):
        """The topic map of the preprocessing config."""
        from vinet_lightning.logs.topics import load_topic_map

        return load_topic_map(self.prep.topics)

    def _stored_channels(self, cs: CacheSet) -> int:
        """Channels per time step in the cache: 6 IMU + the topic map's pwm_fields."""
        for e in cs.entries:
            if int(e.meta["samples"]):
                return int(np.load(e.dir / "imu.npy", mmap_mode="r").shape[2])
        return 6 + len(self.prep_topics.pwm_fields)

    def _imu_stats(self, rows: np.ndarray, cs: CacheSet) -> tuple[np.ndarray, np.ndarray]:
        """Per-channel mean and std over every time step of the train rows (two passes, float64,
        NaN-aware so logs without PWM do not poison the PWM channels)."""
        offsets = np.cumsum([0] + [int(e.meta["samples"]) for e in cs.entries])
        c = self._stored_channels(cs)

        def chunks():
            for k, e in enumerate(cs.entries):
                local = rows[(rows >= offsets[k]) & (rows < offsets[k + 1])] - offsets[k]
                if len(local):
                    imu = np.load(e.dir / "imu.npy", mmap_mode="r")
                    for a in range(0, len(local), 4096):
                        yield np.asarray(imu[local[a : a + 4096]], dtype=np.float64).reshape(-1, c)

        s, n = np.zeros(c), np.zeros(c)
        for x in chunks():
            s += np.nansum(x, 0)
            n += np.isfinite(x).sum(0)
        if not n.any():
            return np.zeros(c), np.ones(c)
        mean = s / np.maximum(n, 1)
        ss = np.zeros(c)
        for x in chunks():
            ss += np.nansum((x - mean) ** 2, 0)
        std = np.sqrt(ss / np.maximum(n, 1))
        # a constant channel (e.g. PWM of a straight run) must not blow up after normalising
        return mean, np.maximum(std, 1e-3)

    def dataset(self, split: str, augment: bool = False) -> CachedBatches:
        """The batched dataset of one split (``train``, ``val``, ``test``) after ``setup()``."""
        if self.cache is None:
            self.setup()
        aug = Augment(seed=self.seed) if augment else None
        return CachedBatches(
            self.entries,
            self.split_rows[split],
            self._labels,
            self._semantic,
            np.asarray(self.imu_mean),
            np.asarray(self.imu_std),
            self.imu_channels,
            with_image=self.modality != "imu",
            patch_px=self.prep.patch.size_px,
            augment=aug,
        )

    def _loader(self, split: str, train: bool) -> DataLoader:
        ds = self.dataset(split, augment=train and self.augment)
        sampler = batch_sampler(
            len(ds), self.batch_size, train, self.seed, train and self.drop_last
        )
        return VINetLoader(
            ds,
            batch_size=None,
            sampler=sampler,
            num_workers=self.num_workers,
            persistent_workers=self.num_workers > 0,
            pin_memory=False,
        )

    def train_dataloader(self) -> DataLoader:
        """Shuffled (seeded) training batches, augmented if ``augment``."""
        return self._loader("train", True)

    def val_dataloader(self) -> DataLoader:
        """Validation batches in order, never augmented."""
        return self._loader("val", False)

    def test_dataloader(self) -> DataLoader:
        """Test batches in order (known_unknown: unknown terrains, labels = navigation labels)."""
        return self._loader("test", False)

    def predict_dataloader(self) -> DataLoader:
        """Same as the test batches."""
        return self._loader("test", False)

    def summary(self) -> dict[str, dict[str, int]]:
        """Samples per split and terrain (after ``setup()``)."""
        out: dict[str, dict[str, int]] = {}
        for name, rows in self.split_rows.items():
            t, c = np.unique(self._index["terrain"][rows], return_counts=True)
            out[name] = {str(a): int(b) for a, b in zip(t, c)}
        return out

    def state_dict(self) -> dict[str, Any]:
        """Normalisation, split rows and what they refer to, and the resolved preprocessing
        settings (``prep``: :meth:`PrepConfig.resolved`, ``prep_fingerprint``), so a checkpoint
        carries what the run-time predictor must reproduce (saved in checkpoints)."""
        return {
            "fingerprint": self.fingerprint,
            "prep": self.prep.resolved(),
            "prep_fingerprint": self.prep.fingerprint(),
            "imu_mean": list(self.imu_mean),
            "imu_std": list(self.imu_std),
            "imu_channels": self.imu_channels,
            "class_names": list(self.class_names),
            "catalog": self.catalog.to_dict(),
            "label_map": self.label_map,
            "label_table": self.label_table,
            "split_spec": dataclasses.asdict(self.spec),
            "split": {k: v.tolist() for k, v in self.split_rows.items()},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore normalisation (and the split, when the cache is the same) before setup."""
        self._restored = dict(state)
        if self.cache is not None:  # already set up: apply normalisation now
            self.imu_mean = list(state["imu_mean"])[: self.imu_channels]
            self.imu_std = list(state["imu_std"])[: self.imu_channels]

    @property
    def prep_root(self) -> Path | None:
        """The cache folder of this preprocessing config (after setup)."""
        return self.cache.root if self.cache else None
