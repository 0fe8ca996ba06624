"""A VINet checkpoint as data: read safely (``weights_only=True``: no code in a file ever runs),
its datamodule's saved state and the model description it carries.

The one reader of a checkpoint's contents for every floor above (lit's module and loader, the
registry, deploy, nav): it needs no LightningModule, so the module that writes the checkpoint
and the code that reads it import this, not each other.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.model import ModelDescription, describe_model
from vinet_lightning.errors import UserError

__all__ = [
    "CHECKPOINT_KEY",
    "CheckpointRefused",
    "datamodule_state",
    "description_from_checkpoint",
    "read_checkpoint_dict",
]

#: the section every VINet checkpoint carries (format version, class names, network settings,
#: the model description under ``spec``)
CHECKPOINT_KEY = "vinet"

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
        m = re.search(r"WeightsUnpickler error:\s*([^\n]+)", text)
        first = m.group(1) if m else (text.splitlines()[0] if text else type(exc).__name__)
        if m:  # not a pickle a checkpoint writer makes (refused before anything was built)
            first = f"weights-only unpickler: {first.strip()}"
        raise UserError(
            f"{option} {path}: not a readable PyTorch checkpoint ({first[:200]})"
        ) from None
    if not isinstance(raw, dict):
        raise UserError(f"{option} {path}: not a Lightning checkpoint (a {type(raw).__name__})")
    return raw


def datamodule_state(raw: dict[str, Any]) -> dict[str, Any] | None:
    """The datamodule's saved state in a checkpoint dict (Lightning stores it under the class
    name, VINetDataModule or another): the first section with ``imu_mean`` and ``imu_std``."""
    states = [raw.get("VINetDataModule")] + [v for k, v in raw.items() if k != "VINetDataModule"]
    return next(
        (v for v in states if isinstance(v, dict) and v.get("imu_mean") and v.get("imu_std")), None
    )


def description_from_checkpoint(raw: dict[str, Any], where: str) -> ModelDescription | None:
    """The checkpoint's ModelDescription (``vinet.spec``, written at ``fit``; an older format is
    migrated on read). A checkpoint from before descriptions existed gets the same description
    derived from its sections (what ``fit`` now does at saving; ``lit.checkpoint upgrade``
    writes it in); None without preprocessing settings. ConfigError naming the field when the
    stored description is malformed or of an unknown format."""
    section = raw.get(CHECKPOINT_KEY) or {}
    if "spec" in section:
        return ModelDescription.from_dict(section["spec"], f"{where}: vinet.spec")
    dm = datamodule_state(raw)
    net = section.get("net")
    if dm is None or not isinstance(net, dict) or not isinstance(dm.get("prep"), dict):
        return None  # older than the preprocessing settings too: see nav's --prep
    return describe_model(net, section, dm, where)
