"""Test-only callbacks, importable by class path from the CLI under test."""

from __future__ import annotations

import json
from pathlib import Path

import lightning.pytorch as pl


class KeyboardInterruptAt(pl.Callback):
    """Raise KeyboardInterrupt (what Ctrl-C raises) at a given global step."""

    def __init__(self, step: int = 3) -> None:
        self.step = step

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        """Interrupt once the trainer reaches ``step``."""
        if trainer.global_step == self.step:
            raise KeyboardInterrupt


class RecordTrainStart(pl.Callback):
    """Write the global step and epoch at which training (re)starts to a JSON file."""

    def __init__(self, path: str = "train_start.json") -> None:
        self.path = Path(path)

    def on_train_start(self, trainer, pl_module) -> None:
        """Record where the loop starts (a resumed fit starts where the checkpoint stopped)."""
        self.path.write_text(
            json.dumps({"global_step": trainer.global_step, "epoch": trainer.current_epoch})
        )
