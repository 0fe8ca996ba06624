"""Real VINet checkpoints for tests and benches: a network fitted one step by a Lightning Trainer.

The Trainer is the plain CPU one (no logger, no checkpointing, no validation, no progress bar);
the caller sets what the checkpoint should carry (class names, normalisation statistics) on the
module and datamodule before ``trainer.save_checkpoint(path)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["fit_one_step", "tiny_net"]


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
