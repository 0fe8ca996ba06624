"""Training callbacks: checkpoints under the run folder, and a resumable one on Ctrl-C."""

from __future__ import annotations

from pathlib import Path

import lightning.pytorch as pl
from lightning.pytorch.callbacks import ModelCheckpoint
from lightning.pytorch.trainer.states import TrainerFn

from vinet_lightning.errors import UserError

__all__ = ["InterruptCheckpoint", "RunCheckpoint"]


def _default_dir(trainer: pl.Trainer) -> Path:
    return Path(trainer.default_root_dir) / "checkpoints"


class RunCheckpoint(ModelCheckpoint):
    """ModelCheckpoint whose ``dirpath`` defaults to ``<trainer.default_root_dir>/checkpoints``
    (``runs/<experiment>/checkpoints`` with our configs), so ``best.ckpt`` has a known path."""

    def setup(self, trainer: pl.Trainer, pl_module: pl.LightningModule, stage: str) -> None:
        """Resolve the default folder, then set up as ModelCheckpoint."""
        if self.dirpath is None:
            self.dirpath = str(_default_dir(trainer))
        super().setup(trainer, pl_module, stage)


class InterruptCheckpoint(pl.Callback):
    """On Ctrl-C (or a crash) during ``fit``, save ``<dirpath>/<filename>.ckpt``; resume with
    ``fit ... --ckpt_path <that file>``.

    Unlike Lightning's ``OnExceptionCheckpoint``, its presence does not make every later ``fit``
    resume from ``last`` silently: a fresh ``fit`` starts fresh, a resume is asked for by path.
    A user's configuration error (before any step) leaves no file.
    """

    def __init__(self, dirpath: str | None = None, filename: str = "interrupted") -> None:
        self.dirpath = Path(dirpath) if dirpath else None
        self.filename = filename

    def path(self, trainer: pl.Trainer) -> Path:
        """Where the checkpoint goes (default ``<trainer.default_root_dir>/checkpoints``)."""
        return (self.dirpath or _default_dir(trainer)) / f"{self.filename}.ckpt"

    def on_exception(
        self, trainer: pl.Trainer, pl_module: pl.LightningModule, exception: BaseException
    ) -> None:
        """Save a full checkpoint (model, optimizer, loops) if any step has run."""
        if trainer.state.fn != TrainerFn.FITTING or isinstance(exception, UserError):
            return
        if trainer.global_step == 0:
            return
        path = self.path(trainer)
        trainer.save_checkpoint(path)
        if trainer.is_global_zero:
            print(
                f"saved {path} at epoch {trainer.current_epoch}, step {trainer.global_step}; "
                f"resume with: fit ... --ckpt_path {path}",
                flush=True,
            )
