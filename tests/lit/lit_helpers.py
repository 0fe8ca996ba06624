"""Test-only callbacks, importable by class path from the CLI under test."""

from __future__ import annotations

import lightning.pytorch as pl


class KeyboardInterruptAt(pl.Callback):
    """Raise KeyboardInterrupt (what Ctrl-C raises) at a given global step."""

    def __init__(self, step: int = 3) -> None:
        self.step = step

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        """Interrupt once the trainer reaches ``step``."""
        if trainer.global_step == self.step:
            raise KeyboardInterrupt
