"""Training data: the sample cache, splits, navigation labels, batches and the LightningDataModule.

Logs are read by :mod:`vinet_lightning.logs`, samples made by :mod:`vinet_lightning.preprocess`;
this package caches those samples and serves them for training. The datamodule (which imports
Lightning) loads on first use.
"""

from __future__ import annotations

from typing import Any

__all__ = ["VINetDataModule"]


# Kept lazy (issue 29 allows a lazy face that saves > 0.5 s, measured): the configs and every saved
# LightningCLI config name the datamodule `vinet_lightning.data.VINetDataModule`, so the package
# must give it; importing it eagerly would load Lightning and torch for every importer of any
# vinet_lightning.data module (nav's commands import data.labels). bench_cli_startup.py, probes
# data.labels and data.datamodule: 0.07 s against 18 s (bench/results/cli_startup_house_after.json,
# 2 cores at load 2-6; 8.7 s on a quieter machine).
def __getattr__(name: str) -> Any:
    if name == "VINetDataModule":
        from vinet_lightning.data.datamodule import VINetDataModule

        return VINetDataModule
    raise AttributeError(f"module 'vinet_lightning.data' has no attribute {name!r}")
