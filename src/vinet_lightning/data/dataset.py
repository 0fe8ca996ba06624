"""Batched reads from memory-mapped cache entries: one ``__getitem__`` returns a whole batch.

A DataLoader with ``batch_size=None`` and a BatchSampler as ``sampler`` hands each list of row
ids to :meth:`CachedBatches.__getitem__`, which gathers the rows entry by entry (sorted, so reads
stay local) with numpy fancy indexing and converts once per batch; this is what lets loading run
at tens of thousands of samples per second.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch.utils.data import BatchSampler, Dataset, RandomSampler, SequentialSampler

from vinet_lightning.data.cache import CacheEntry

__all__ = ["CachedBatches", "batch_sampler"]


class CachedBatches(Dataset):
    """Samples ``rows`` (global ids over ``entries``) as dict batches per the batch contract."""

    def __init__(
        self,
        entries: Sequence[CacheEntry],
        rows: np.ndarray,
        labels: np.ndarray,
        semantic: np.ndarray,
        imu_mean: np.ndarray,
        imu_std: np.ndarray,
        imu_channels: int = 8,
        with_image: bool = True,
        patch_px: int = 128,
        augment: Callable[[dict], dict] | None = None,
    ) -> None:
        """``rows``: global ids of this split; ``labels``/``semantic``: per global id."""
        self.entries = list(entries)
        self.rows = np.asarray(rows, dtype=np.int64)
        self.labels = labels
        self.semantic = semantic
        self.mean = np.asarray(imu_mean, dtype=np.float32)[:imu_channels]
        self.inv_std = (1.0 / np.asarray(imu_std, dtype=np.float32))[:imu_channels]
        self.c = imu_channels
        self.with_image = with_image
        self.p = patch_px
        self.augment = augment
        sizes = [int(e.meta["samples"]) for e in self.entries]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self._arrays: list | None = None  # opened lazily (after fork, in each worker)

    def __len__(self) -> int:
        return len(self.rows)

    def __getstate__(self) -> dict:
        # workers reopen the memmaps themselves instead of receiving copies of the data
        return {**self.__dict__, "_arrays": None}

    def _open(self) -> list:
        if self._arrays is None:
            self._arrays = [e.arrays() for e in self.entries]
        return self._arrays

    def __getitem__(self, positions: Sequence[int] | int) -> dict[str, torch.Tensor]:
        """A batch for positions (into ``rows``); an int gives a batch of one."""
        pos = np.atleast_1d(np.asarray(positions, dtype=np.int64))
        gid = self.rows[pos]
        arrays = self._open()
        b = len(gid)
        imu = np.empty((b, arrays[0][1].shape[1] if arrays else 60, self.c), dtype=np.float32)
        img = np.zeros((b, 3, self.p, self.p), dtype=np.uint8) if self.with_image else None
        ent = np.searchsorted(self.offsets, gid, side="right") - 1
        for e in np.unique(ent):
            sel = np.flatnonzero(ent == e)
            local = gid[sel] - self.offsets[e]
            order = np.argsort(local, kind="stable")
            sel, local = sel[order], local[order]
            images, imu_e, index = arrays[e]
            imu[sel] = imu_e[local, :, : self.c]
            if img is not None:
                rows = index["img"][local]
                ok = rows >= 0
                if ok.any():
                    img[sel[ok]] = images[rows[ok]]
        imu -= self.mean
        imu *= self.inv_std
        out = {
            "imu": torch.from_numpy(imu),
            "label": torch.from_numpy(self.labels[gid].astype(np.int64)),
            "semantic": torch.from_numpy(self.semantic[gid].astype(np.int64)),
            "index": torch.from_numpy(gid),
        }
        if img is not None:
            out["image"] = torch.from_numpy(img).mul(1.0 / 255.0)  # uint8 * float -> float32
        else:
            out["image"] = torch.zeros(1, 3, self.p, self.p).expand(b, -1, -1, -1)
        if self.augment is not None:
            out = self.augment(out)
        return out


def batch_sampler(n: int, batch_size: int, shuffle: bool, seed: int, drop_last: bool) -> BatchSampler:
    """Batches of positions in [0, n): shuffled with a seeded generator, or in order."""
    if shuffle:
        g = torch.Generator()
        g.manual_seed(seed)
        base = RandomSampler(range(n), generator=g)
    else:
        base = SequentialSampler(range(n))
    return BatchSampler(base, batch_size=batch_size, drop_last=drop_last)
