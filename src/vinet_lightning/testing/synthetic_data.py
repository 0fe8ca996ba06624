"""A tiny in-memory datamodule with VINetDataModule's batch contract (smoke tests, benches, DDP)."""

from __future__ import annotations

import hashlib

import lightning.pytorch as pl
import torch
from torch.utils.data import DataLoader, Dataset

__all__ = ["SyntheticDataModule"]


class _TensorDictDataset(Dataset):
    def __init__(self, tensors: dict[str, torch.Tensor]) -> None:
        self.tensors = tensors
        self.n = len(tensors["label"])

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        return {k: v[i] for k, v in self.tensors.items()}


class SyntheticDataModule(pl.LightningDataModule):
    """Random but learnable samples: each class has a patch colour and an IMU vibration frequency.

    Batches are dicts like ``vinet_lightning.data.VINetDataModule``'s: ``image`` (B, 3, P, P) in
    [0, 1], ``imu`` (B, D, C), ``label``, ``semantic``, ``index``. The test split holds
    ``unknown_terrains`` terrains that look like a known class with shifted colour and vibration
    (their navigation label), as in the paper's ``cls5`` setting; with 0 it holds known terrains.
    Like Lightning's BoringModel data, it is for tests and benchmarks, never for results.
    """

    def __init__(
        self,
        num_classes: int = 5,
        imu_channels: int = 8,
        patch_size: int = 32,
        window: int = 60,
        n_train: int = 64,
        n_val: int = 32,
        n_test: int = 32,
        unknown_terrains: int = 2,
        batch_size: int = 16,
        noise: float = 0.5,
        missing_class: str | None = None,
        seed: int = 0,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()
        self.class_names = [f"terrain_{i}" for i in range(num_classes)]
        self.terrain_names = self.class_names + [f"unknown_{i}" for i in range(unknown_terrains)]
        self.num_classes = num_classes
        self.imu_channels = imu_channels
        self.imu_mean = [0.0] * imu_channels
        self.imu_std = [1.0] * imu_channels
        self.label_table = "synthetic"
        self.fingerprint = hashlib.sha256(repr(sorted(self.hparams.items())).encode()).hexdigest()[
            :16
        ]
        self._splits: dict[str, _TensorDictDataset] = {}

    def _make(self, n: int, seed: int, unknown: bool) -> _TensorDictDataset:
        hp = self.hparams
        g = torch.Generator().manual_seed(seed)
        if unknown and hp.unknown_terrains:
            semantic = hp.num_classes + torch.randint(0, hp.unknown_terrains, (n,), generator=g)
            label = (semantic - hp.num_classes) % hp.num_classes  # its "navigation label"
            shift = 0.15
        else:
            allowed = [i for i, c in enumerate(self.class_names) if c != hp.missing_class]
            label = torch.tensor(allowed)[torch.randint(0, len(allowed), (n,), generator=g)]
            semantic = label.clone()
            shift = 0.0
        frac = (label.float() + 0.5) / hp.num_classes
        colour = torch.stack([frac, 1 - frac, (frac * 3) % 1], dim=1) + shift  # (n, 3)
        image = colour[:, :, None, None] + 0.25 * hp.noise * torch.randn(
            n, 3, hp.patch_size, hp.patch_size, generator=g
        )
        t = torch.arange(hp.window).float() / 30.0
        freq = 1.0 + 2.0 * label.float() + 3.0 * shift
        phase = 6.28 * torch.rand(n, 1, generator=g)
        wave = torch.sin(2 * torch.pi * freq[:, None] * t[None] + phase)  # (n, D)
        imu = wave[:, :, None] + hp.noise * torch.randn(n, hp.window, hp.imu_channels, generator=g)
        return _TensorDictDataset(
            {
                "image": (image.clamp(0, 1) * 255).round().to(torch.uint8),  # batch contract
                "imu": imu.float(),
                "label": label.long(),
                "semantic": semantic.long(),
                "index": torch.arange(n),
            }
        )

    def setup(self, stage: str | None = None) -> None:
        """Build all three splits (deterministic from ``seed``)."""
        hp = self.hparams
        if not self._splits:
            self._splits = {
                "train": self._make(hp.n_train, hp.seed, unknown=False),
                "val": self._make(hp.n_val, hp.seed + 1, unknown=False),
                "test": self._make(hp.n_test, hp.seed + 2, unknown=True),
            }

    def class_counts(self, split: str) -> dict[str, int]:
        """Samples per class name (of the training target ``label``) in ``split``."""
        labels = self._splits[split].tensors["label"]
        return {c: int((labels == i).sum()) for i, c in enumerate(self.class_names)}

    def _loader(self, split: str, shuffle: bool) -> DataLoader:
        return DataLoader(
            self._splits[split],
            batch_size=self.hparams.batch_size,
            shuffle=shuffle,
            drop_last=shuffle,  # BatchNorm needs more than one sample per batch
            generator=torch.Generator().manual_seed(self.hparams.seed) if shuffle else None,
        )

    def train_dataloader(self) -> DataLoader:
        """Shuffled, seeded training batches."""
        return self._loader("train", shuffle=True)

    def val_dataloader(self) -> DataLoader:
        """Validation batches (known terrains)."""
        return self._loader("val", shuffle=False)

    def test_dataloader(self) -> DataLoader:
        """Test batches (unknown terrains with navigation labels, if any)."""
        return self._loader("test", shuffle=False)

    def predict_dataloader(self) -> DataLoader:
        """The test split, for ``predict``."""
        return self._loader("test", shuffle=False)

    def state_dict(self) -> dict:
        """Normalisation statistics and class names (as VINetDataModule saves them)."""
        return {"imu_mean": self.imu_mean, "imu_std": self.imu_std, "class_names": self.class_names}
