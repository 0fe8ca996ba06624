"""Read checkpoints safely (``weights_only=True``: no code in a file ever runs) and load a VINet
checkpoint for inference: the module, its classes, its preprocessing and its PerceptionSpec."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.errors import UserError

__all__ = ["CheckpointRefused", "load_vinet_checkpoint", "read_checkpoint_dict"]

_TRAIN_HINT = (
    "train one with `python -m vinet_lightning fit --config conf/experiment/cls5.yaml --config "
    "conf/profile/cpu_smoke.yaml`; it writes runs/cls5/checkpoints/best.ckpt"
)


class CheckpointRefused(UserError):
    """A checkpoint that holds pickled code or objects other than tensors and plain data."""


def _refusal(exc: Exception) -> str | None:
    """The global that torch's weights-only unpickler refused (e.g. ``builtins.exec``), or None
    when the failure is not a refused global (a truncated, corrupt or foreign file)."""
    m = re.search(r"Unsupported global: GLOBAL ([\w.<>]+)", str(exc))
    return m.group(1) if m else None


def read_checkpoint_dict(path: str | Path, option: str = "--ckpt") -> dict[str, Any]:
    """The checkpoint at ``path`` as a dict, read with ``torch.load(weights_only=True)``.

    Only tensors and plain data (dicts, lists, numbers, strings) are unpickled: a file that holds
    anything else — a crafted pickle payload, a pickled module or class — raises one
    :class:`CheckpointRefused` naming ``option``, the file and what it holds, and nothing of it
    runs. A missing or unreadable file, or one that is not a dict: one UserError.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise UserError(f"{option} {path}: no such checkpoint ({_TRAIN_HINT})")
    try:
        raw = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many kinds for a file that is not a checkpoint
        refused = _refusal(exc)
        if refused is not None:
            raise CheckpointRefused(
                f"{option} {path}: refused: it holds the pickled global `{refused}`, which is "
                "neither a tensor nor plain data (a crafted or foreign file); nothing in it was "
                "run. Use a checkpoint written by `python -m vinet_lightning fit`"
            ) from None
        text = str(exc).strip()
        m = re.search(r"WeightsUnpickler error: ([^\n]+)", text)
        first = m.group(1) if m else (text.splitlines()[0] if text else type(exc).__name__)
        raise UserError(
            f"{option} {path}: not a readable PyTorch checkpoint ({first[:200]})"
        ) from None
    if not isinstance(raw, dict):
        raise UserError(f"{option} {path}: not a Lightning checkpoint (a {type(raw).__name__})")
    return raw


def load_vinet_checkpoint(path: str | Path, option: str = "--ckpt"):
    """(module in eval mode, class names, imu_mean, imu_std, imu_channels, prep) of a checkpoint
    written by ``python -m vinet_lightning fit``; ``prep``: the datamodule's resolved
    preprocessing settings (:meth:`PrepConfig.resolved`), None for an older checkpoint. Read
    with :func:`read_checkpoint_dict` (weights only); one UserError for anything else."""
    from vinet_lightning.lit.checks import CHECKPOINT_KEY
    from vinet_lightning.lit.module import VINetModule

    path = Path(path)
    raw = read_checkpoint_dict(path, option)
    if not isinstance(raw.get(CHECKPOINT_KEY), dict):
        raise UserError(
            f"{option} {path}: not a VINet checkpoint (no {CHECKPOINT_KEY!r} section); it was "
            "written by another model — pass one saved by `python -m vinet_lightning fit`"
        )
    dm = datamodule_state(raw)
    if dm is None:
        raise UserError(
            f"{option} {path}: has no IMU normalisation (VINetDataModule imu_mean/imu_std); the "
            "predictor needs the train-split statistics — use a checkpoint of a fit with "
            "vinet_lightning.data.VINetDataModule"
        )
    try:
        # the dict is already read safely; Lightning reads the file again, weights only too
        module = VINetModule.load_from_checkpoint(path, map_location="cpu", weights_only=True)
    except UserError:
        raise
    except Exception as exc:
        raise UserError(f"{option} {path}: cannot rebuild the VINet from it ({exc})") from None
    module.eval()
    classes = list(raw[CHECKPOINT_KEY].get("class_names") or module.class_names)
    channels = int(dm.get("imu_channels", module.net_config.imu_dims))
    if module.net_config.uses_imu and channels != module.net_config.imu_dims:
        raise UserError(
            f"{option} {path}: datamodule imu_channels {channels} != net imu_dims "
            f"{module.net_config.imu_dims}"
        )
    mean = np.asarray(dm["imu_mean"], dtype=np.float64)[:channels]
    std = np.asarray(dm["imu_std"], dtype=np.float64)[:channels]
    prep = dm.get("prep")
    if prep is not None and not isinstance(prep, dict):
        raise UserError(
            f"{option} {path}: datamodule 'prep' is {type(prep).__name__}, not settings"
        )
    return module, classes, mean, std, channels, prep


def datamodule_state(raw: dict[str, Any]) -> dict[str, Any] | None:
    """The datamodule's saved state in a checkpoint dict (Lightning stores it under the class
    name, VINetDataModule or another): the first section with ``imu_mean`` and ``imu_std``."""
    states = [raw.get("VINetDataModule")] + [v for k, v in raw.items() if k != "VINetDataModule"]
    return next(
        (v for v in states if isinstance(v, dict) and v.get("imu_mean") and v.get("imu_std")), None
    )
