"""Load a VINet checkpoint for inference (the module, its classes, its preprocessing and its
ModelDescription), upgrade an older one, and write the weights-only copy a registered version
holds. Reading a checkpoint's contents (weights only) is :mod:`vinet_lightning.artifacts.
checkpoint_dict`'s, which the LightningModule uses too."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.artifacts.checkpoint_dict import (
    CHECKPOINT_KEY,
    datamodule_state,
    description_from_checkpoint,
    read_checkpoint_dict,
)
from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.errors import UserError
from vinet_lightning.lit.module import VINetModule

__all__ = [
    "load_vinet_checkpoint",
    "upgrade_checkpoint",
    "weights_only_checkpoint",
]


def load_vinet_checkpoint(path: str | Path, option: str = "--ckpt"):
    """(module in eval mode, class names, imu_mean, imu_std, imu_channels, prep) of a checkpoint
    written by ``python -m vinet_lightning fit``; ``prep``: the datamodule's resolved
    preprocessing settings (:meth:`PrepConfig.resolved`), None for an older checkpoint. Read
    with :func:`read_checkpoint_dict` (weights only); one UserError for anything else."""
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
    module.spec = description_from_checkpoint(raw, f"{option} {path}")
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


def upgrade_checkpoint(src: str | Path, dst: str | Path) -> ModelDescription:
    """Write ``src`` (a checkpoint from before model descriptions) to ``dst`` with its spec in
    ``vinet.spec``; the one-time upgrade of an older run (`python -m vinet_lightning.lit.
    checkpoint upgrade OLD NEW`). UserError when it has no preprocessing settings to build one
    from (retrain it with VINetDataModule)."""
    import torch

    from vinet_lightning.atomic import atomic_path

    raw = read_checkpoint_dict(src, "checkpoint")
    if not isinstance(raw.get(CHECKPOINT_KEY), dict):
        raise UserError(f"checkpoint {src}: not a VINet checkpoint (no {CHECKPOINT_KEY!r} section)")
    spec = description_from_checkpoint(raw, f"checkpoint {src}")
    if spec is None:
        raise UserError(
            f"checkpoint {src}: no preprocessing settings (datamodule `prep`) to build its "
            "ModelDescription from; it was trained on data a robot cannot compute (synthetic) or "
            "before the settings were saved — retrain it with vinet_lightning.data.VINetDataModule"
        )
    raw[CHECKPOINT_KEY]["spec"] = spec.to_dict()
    with atomic_path(Path(dst)) as tmp:
        torch.save(raw, tmp)
    return spec


#: what a weights-only checkpoint keeps of a full one (no optimizer, scheduler, loop or
#: callback state: what a registered version needs to predict, not to resume training)
_WEIGHTS_KEEP = (
    "state_dict",
    "hyper_parameters",
    "datamodule_hyper_parameters",
    "pytorch-lightning_version",
    "epoch",
    "global_step",
)


def weights_only_checkpoint(src: str | Path, dst: str | Path) -> str:
    """Write the weights-only copy of checkpoint ``src`` to ``dst`` (atomically): the network's
    weights, hyper-parameters, the VINet section with its ModelDescription, the datamodule's
    normalisation and settings (not its split rows), linked to ``src`` by its sha256
    (``vinet.source_checkpoint_sha256``); returns that sha256. It loads like any checkpoint
    (``load_vinet_checkpoint``, Lightning's ``load_from_checkpoint``) but cannot resume a fit."""
    import torch

    from vinet_lightning.atomic import atomic_path
    from vinet_lightning.hashing import sha256_file

    raw = read_checkpoint_dict(src, "checkpoint")
    section = raw.get(CHECKPOINT_KEY)
    if not isinstance(section, dict):
        raise UserError(f"checkpoint {src}: not a VINet checkpoint (no {CHECKPOINT_KEY!r} section)")
    out: dict[str, Any] = {k: raw[k] for k in _WEIGHTS_KEEP if k in raw}
    for name, value in raw.items():  # the datamodule's state, under its class name
        if isinstance(value, dict) and value.get("imu_mean") and value.get("imu_std"):
            out[name] = {k: v for k, v in value.items() if k != "split"}
    section = dict(section)
    section["source_checkpoint_sha256"] = section.get("source_checkpoint_sha256") or sha256_file(
        src
    )
    spec = description_from_checkpoint(raw, f"checkpoint {src}")
    if spec is not None:  # in this code's format (an older one is migrated)
        section["spec"] = spec.to_dict()
    out[CHECKPOINT_KEY] = section
    out["state_dict"] = {k: v.detach().clone().contiguous() for k, v in raw["state_dict"].items()}
    with atomic_path(Path(dst)) as tmp:
        torch.save(out, tmp)
    return section["source_checkpoint_sha256"]


def main(argv: list[str] | None = None) -> int:
    """``python -m vinet_lightning.lit.checkpoint upgrade OLD.ckpt NEW.ckpt``."""
    import argparse

    from vinet_lightning.cli import user_errors_exit

    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.lit.checkpoint",
        description="One-time upgrade of a checkpoint from before model descriptions: writes a copy "
        "with its spec (network, preprocessing, channels, classes, normalisation) in vinet.spec, "
        "read weights only.",
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    up = sub.add_parser("upgrade", help="write OLD with its ModelDescription to NEW")
    up.add_argument("src", metavar="OLD", help="checkpoint of `python -m vinet_lightning fit`")
    up.add_argument("dst", metavar="NEW", help="where the upgraded copy goes (may be OLD)")
    args = ap.parse_args(argv)

    @user_errors_exit
    def run() -> int:
        spec = upgrade_checkpoint(args.src, args.dst)
        print(
            f"wrote {args.dst}: spec D={spec.window}, C={spec.imu_channels}, patch "
            f"{spec.patch_px} px, pairing {spec.pairing}, classes {', '.join(spec.class_names)}"
        )
        return 0

    return run()


if __name__ == "__main__":
    import sys

    sys.exit(main())
