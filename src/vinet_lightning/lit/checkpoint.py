"""Read checkpoints safely (``weights_only=True``: no code in a file ever runs) and load a VINet
checkpoint for inference: the module, its classes, its preprocessing and its PerceptionSpec."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.errors import UserError
from vinet_lightning.perception.spec import PerceptionSpec, spec_of

__all__ = [
    "CheckpointRefused",
    "datamodule_state",
    "load_vinet_checkpoint",
    "read_checkpoint_dict",
    "spec_from_checkpoint",
    "upgrade_checkpoint",
]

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
    module.spec = spec_from_checkpoint(raw, f"{option} {path}")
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


def spec_from_checkpoint(raw: dict[str, Any], where: str) -> PerceptionSpec | None:
    """The checkpoint's PerceptionSpec (``vinet.spec``, written at ``fit``). A checkpoint from
    before specs existed gets the same spec derived from its sections (what ``fit`` now does at
    saving; :func:`upgrade_checkpoint` writes it in); None without preprocessing settings
    (synthetic data). ConfigError naming the field when the stored spec is malformed."""
    from vinet_lightning.lit.checks import CHECKPOINT_KEY

    section = raw.get(CHECKPOINT_KEY) or {}
    if "spec" in section:
        return PerceptionSpec.from_dict(section["spec"], f"{where}: vinet.spec")
    dm = datamodule_state(raw)
    net = section.get("net")
    if dm is None or not isinstance(net, dict) or not isinstance(dm.get("prep"), dict):
        return None  # older than the preprocessing settings too: see nav's --prep
    return spec_of(net, section, dm, where)


def upgrade_checkpoint(src: str | Path, dst: str | Path) -> PerceptionSpec:
    """Write ``src`` (a checkpoint from before PerceptionSpecs) to ``dst`` with its spec in
    ``vinet.spec``; the one-time upgrade of an older run (`python -m vinet_lightning.lit.
    checkpoint upgrade OLD NEW`). UserError when it has no preprocessing settings to build one
    from (retrain it with VINetDataModule)."""
    import torch

    from vinet_lightning.atomic import atomic_path
    from vinet_lightning.lit.checks import CHECKPOINT_KEY

    raw = read_checkpoint_dict(src, "checkpoint")
    if not isinstance(raw.get(CHECKPOINT_KEY), dict):
        raise UserError(f"checkpoint {src}: not a VINet checkpoint (no {CHECKPOINT_KEY!r} section)")
    spec = spec_from_checkpoint(raw, f"checkpoint {src}")
    if spec is None:
        raise UserError(
            f"checkpoint {src}: no preprocessing settings (datamodule `prep`) to build its "
            "PerceptionSpec from; it was trained on data a robot cannot compute (synthetic) or "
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
    weights, hyper-parameters, the VINet section with its PerceptionSpec, the datamodule's
    normalisation and settings (not its split rows), linked to ``src`` by its sha256
    (``vinet.source_checkpoint_sha256``); returns that sha256. It loads like any checkpoint
    (``load_vinet_checkpoint``, Lightning's ``load_from_checkpoint``) but cannot resume a fit."""
    import torch

    from vinet_lightning.atomic import atomic_path
    from vinet_lightning.hashing import sha256_file
    from vinet_lightning.lit.checks import CHECKPOINT_KEY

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
    if "spec" not in section:
        spec = spec_from_checkpoint(raw, f"checkpoint {src}")
        if spec is not None:
            section["spec"] = spec.to_dict()
    out[CHECKPOINT_KEY] = section
    out["state_dict"] = {k: v.detach().clone().contiguous() for k, v in raw["state_dict"].items()}
    with atomic_path(Path(dst)) as tmp:
        torch.save(out, tmp)
    return section["source_checkpoint_sha256"]


def datamodule_state(raw: dict[str, Any]) -> dict[str, Any] | None:
    """The datamodule's saved state in a checkpoint dict (Lightning stores it under the class
    name, VINetDataModule or another): the first section with ``imu_mean`` and ``imu_std``."""
    states = [raw.get("VINetDataModule")] + [v for k, v in raw.items() if k != "VINetDataModule"]
    return next(
        (v for v in states if isinstance(v, dict) and v.get("imu_mean") and v.get("imu_std")), None
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m vinet_lightning.lit.checkpoint upgrade OLD.ckpt NEW.ckpt``."""
    import argparse

    from vinet_lightning.cli import user_errors_exit

    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.lit.checkpoint",
        description="One-time upgrade of a checkpoint from before PerceptionSpecs: writes a copy "
        "with its spec (network, preprocessing, channels, classes, normalisation) in vinet.spec, "
        "read weights only.",
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    up = sub.add_parser("upgrade", help="write OLD with its PerceptionSpec to NEW")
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
