"""Real VINet checkpoints for tests and benches: a network fitted one step by a Lightning Trainer.

The Trainer is the plain CPU one (no logger, no checkpointing, no validation, no progress bar);
the caller sets what the checkpoint should carry (class names, normalisation statistics) on the
module and datamodule before ``trainer.save_checkpoint(path)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["fit_one_step", "paper_checkpoint", "tiny_net"]


def tiny_net(num_classes: int, window: int = 60) -> Any:
    """A ``VINetConfig`` at the real input sizes (128 px patches, 8 IMU channels, ``window``
    samples) with the smallest widths: mobilenetv3_small_050, shared 32, attention 16, IMU
    hidden 8, head hidden 16."""
    from vinet_lightning.models.config import VINetConfig

    return VINetConfig(
        num_classes=num_classes,
        backbone="mobilenetv3_small_050",
        patch_size=128,
        imu_dims=8,
        window=window,
        shared_dim=32,
        attn_dim=16,
        imu_hidden=8,
        head_hidden=16,
    )


def fit_one_step(model: Any, datamodule: Any, root: Path) -> Any:
    """Fit ``model`` (a ``VINetModule``) one training step on ``datamodule`` with a CPU Lightning
    Trainer whose files go under ``root``; returns the Trainer, to save the checkpoint with."""
    import lightning.pytorch as pl

    trainer = pl.Trainer(
        max_steps=1,
        accelerator="cpu",
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        limit_val_batches=0,
        default_root_dir=root,
    )
    trainer.fit(model, datamodule=datamodule)
    return trainer


def paper_checkpoint(path: Path, backbone: str = "efficientnet_b0") -> Path:
    """A real VINet checkpoint at ``path`` at the real input sizes (128 px, 8 IMU channels, 60
    samples), fitted one step on synthetic tensors, carrying the paper's classes and catalog and
    non-trivial IMU statistics in its datamodule state (what the registry reads)."""
    import torch

    from vinet_lightning.lit.module import VINetModule
    from vinet_lightning.models.config import VINetConfig
    from vinet_lightning.terrains import load_catalog
    from vinet_lightning.testing.synthetic_data import SyntheticDataModule

    net = VINetConfig(num_classes=5, backbone=backbone, patch_size=128, imu_dims=8, window=60)
    model = VINetModule(net=net)
    sizes = dict(n_train=40, n_val=4, n_test=4, unknown_terrains=0, batch_size=4)
    dm = SyntheticDataModule(num_classes=5, patch_size=128, **sizes)
    trainer = fit_one_step(model, dm, path.parent)
    cat = load_catalog("paper")
    model.class_names = list(cat.known)
    model.catalog = cat.to_dict()
    dm.imu_mean = [0.01, -0.002, 9.8, 0.0, 0.0, 0.01, 0.5, 0.52]
    dm.imu_std = [0.3, 0.2, 0.08, 0.05, 0.05, 0.12, 0.15, 0.16]
    trainer.save_checkpoint(path)
    raw = torch.load(path, map_location="cpu", weights_only=True)
    raw["SyntheticDataModule"].update(catalog=cat.to_dict(), label_map={}, imu_channels=8)
    torch.save(raw, path)
    return path
