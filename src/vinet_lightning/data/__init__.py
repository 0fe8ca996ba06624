"""Training data: the sample cache, splits, navigation labels, batches and the LightningDataModule.

Logs are read by :mod:`vinet_lightning.logs`, samples made by :mod:`vinet_lightning.preprocess`;
this package caches those samples and serves them for training. The datamodule (which imports
Lightning) loads on first use.
"""

from __future__ import annotations

from typing import Any

__all__ = ["VINetDataModule"]


def __getattr__(name: str) -> Any:
    if name == "VINetDataModule":
        from vinet_lightning.data.datamodule import VINetDataModule

        return VINetDataModule
    raise AttributeError(f"module 'vinet_lightning.data' has no attribute {name!r}")
