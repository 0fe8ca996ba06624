"""Consistency checks before training: datamodule vs network, checkpoint vs configuration."""

from __future__ import annotations

import warnings
from dataclasses import asdict, fields
from typing import Any

from vinet_lightning.artifacts.checkpoint_dict import CHECKPOINT_KEY
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.models.config import VINetConfig

__all__ = [
    "check_batch",
    "check_checkpoint",
    "check_checkpoint_classes",
    "check_datamodule",
    "check_num_classes",
    "data_geometry",
]


# settings that do not change the weights' shapes or meaning
_IGNORED = {"pretrained", "dropout"}


def check_datamodule(dm: Any, cfg: VINetConfig, stage: str | None) -> None:
    """Raise one ConfigError if ``dm`` (after ``setup``) cannot feed a network built from ``cfg``."""
    name = type(dm).__name__
    for attr in ("class_names", "imu_channels"):
        if not hasattr(dm, attr):
            raise ConfigError(
                f"data: {name} has no attribute {attr!r} after setup(); it must follow the "
                "VINetDataModule batch contract (class_names, imu_channels, ...)"
            )
    classes = list(dm.class_names)
    check_num_classes(dm, cfg.num_classes)
    if cfg.uses_imu and int(dm.imu_channels) != cfg.imu_dims:
        raise ConfigError(
            f"model.net.imu_dims is {cfg.imu_dims}, but data ({name}) yields IMU windows with "
            f"{dm.imu_channels} channels; set --model.net.imu_dims {dm.imu_channels} or change the "
            "datamodule's channel choice (6 = IMU, 8 = IMU + PWM)"
        )
    for attr, want in (("window", cfg.window), ("patch_size", cfg.patch_size)):
        have = getattr(dm, attr, None)
        if isinstance(have, int) and have != want:
            raise ConfigError(
                f"model.net.{attr} is {want}, but data ({name}) has {attr}={have}; make them equal"
            )
    counts_of = _class_counter(dm)
    if stage in ("fit", None) and counts_of is not None:
        for split, fatal in (("train", True), ("val", False)):
            try:
                counts = counts_of(split)
            except (KeyError, ValueError):
                continue
            missing = [c for c in classes if counts.get(c, 0) == 0]
            if not missing:
                continue
            msg = (
                f"data: the {split} split of {name} has no sample of class(es) "
                f"{', '.join(missing)} (counts: {counts}); change the split or the label table"
            )
            if fatal:
                raise ConfigError(msg)
            warnings.warn(msg, stacklevel=2)


def check_num_classes(dm: Any, num_classes: int | None) -> None:
    """One ConfigError when a stated ``model.net.num_classes`` is not the number of classes of
    ``dm`` (set up), naming both numbers and the catalog and split that decide the data's; a
    ``num_classes`` of None (the data's) or one that agrees passes."""
    classes = list(getattr(dm, "class_names", None) or [])
    if num_classes is None or len(classes) == num_classes:
        return
    raise ConfigError(
        f"model.net.num_classes is {num_classes}, but data ({type(dm).__name__})"
        f"{_classes_of(dm)} has {len(classes)} classes {classes}; leave model.net.num_classes "
        f"out (null: the data's), or set it to {len(classes)}"
    )


def _classes_of(dm: Any) -> str:
    """Where a datamodule's classes come from: its terrain catalog and split (VINetDataModule),
    as words for an error; empty for a datamodule that states its classes itself."""
    cat = getattr(dm, "catalog", None)
    if not hasattr(cat, "source"):
        return ""
    split = getattr(getattr(dm, "spec", None), "name", None)
    tail = f"; split {split!r}" if split else ""
    return f" (terrain catalog {cat.name!r}, {cat.source}{tail})"


def data_geometry(dm: Any) -> dict[str, int]:
    """``patch_size``, ``imu_dims`` and ``window`` of the samples ``dm`` yields: its
    preprocessing's (``dm.prep``: VINetDataModule) or its own settings (synthetic data); and
    ``num_classes``, its classes (catalog + split, or the synthetic datamodule's own), once
    ``dm`` is set up."""
    prep = getattr(dm, "prep", None)
    hp = getattr(dm, "hparams", {}) or {}
    if prep is not None and hasattr(prep, "window"):
        patch, window = prep.patch.size_px, prep.window
    else:
        patch, window = hp.get("patch_size"), hp.get("window")
    channels = getattr(dm, "imu_channels", None) or hp.get("imu_channels")
    if None in (patch, window, channels):
        raise ConfigError(
            f"data: {type(dm).__name__} does not say its patch size, IMU channels and window "
            "(prep.patch.size_px, imu_channels, prep.window); give model.net.patch_size, "
            "imu_dims and window"
        )
    out = {"patch_size": int(patch), "imu_dims": int(channels), "window": int(window)}
    classes = list(getattr(dm, "class_names", None) or [])
    if classes:
        out["num_classes"] = len(classes)
    return out


def _class_counter(dm: Any) -> Any:
    """``split -> {class name: samples}`` from ``dm.class_counts(split)`` or, for
    VINetDataModule, ``dm.summary()[split]`` (per terrain; train/val terrains are the classes)."""
    if callable(getattr(dm, "class_counts", None)):
        return dm.class_counts
    if callable(getattr(dm, "summary", None)):
        return lambda split: dm.summary()[split]
    return None


def check_batch(batch: dict, cfg: VINetConfig) -> None:
    """Raise one ConfigError if a batch's shapes do not fit the network (checked once)."""
    image, imu = batch.get("image"), batch.get("imu")
    if (
        cfg.uses_image
        and image is not None
        and tuple(image.shape[1:]) != (3, cfg.patch_size, cfg.patch_size)
    ):
        raise ConfigError(
            f"model.net.patch_size is {cfg.patch_size}, but the data's image batches are "
            f"{tuple(image.shape)}; set --model.net.patch_size {image.shape[-1]}"
        )
    if cfg.uses_imu and imu is not None and tuple(imu.shape[1:]) != (cfg.window, cfg.imu_dims):
        raise ConfigError(
            f"model.net window x imu_dims is {cfg.window} x {cfg.imu_dims}, but the data's IMU "
            f"batches are {tuple(imu.shape)}; set --model.net.window / --model.net.imu_dims"
        )


def check_checkpoint(checkpoint: dict, cfg: VINetConfig, path: str | None) -> dict:
    """The checkpoint's VINet section, after checking it was written by a compatible VINet.

    A checkpoint of another model, or one whose network settings (shared dim, backbone, ...)
    differ from the configuration, raises one UserError naming the checkpoint and the fields.
    """
    where = path or "checkpoint"
    section = checkpoint.get(CHECKPOINT_KEY)
    if not isinstance(section, dict) or "net" not in section:
        raise UserError(
            f"{where}: not a VINet checkpoint (it has no {CHECKPOINT_KEY!r} section); "
            "it was written by another model — pass a checkpoint saved by `vinet_lightning fit`"
        )
    saved = section["net"]
    mine = asdict(cfg)
    diffs = [
        f.name
        for f in fields(VINetConfig)
        if f.name not in _IGNORED
        and f.name in saved
        and mine[f.name] is not None
        and saved[f.name] != mine[f.name]
    ]
    if diffs:
        detail = "; ".join(f"{k}: checkpoint {saved[k]!r}, config {mine[k]!r}" for k in diffs)
        opts = " ".join(f"--model.net.{k} {saved[k]}" for k in diffs)
        raise UserError(
            f"{where}: the checkpoint's network differs from the configuration ({detail}); "
            f"pass {opts} or use a checkpoint of this configuration"
        )
    return section


def check_checkpoint_classes(section: dict, classes: Any, path: str | None) -> None:
    """Raise one UserError when a checkpoint's classes are not the datamodule's (same number of
    classes in another order, or of another terrain catalog, would silently mislabel)."""
    saved = section.get("class_names")
    if not classes or not saved or list(saved) == list(classes):
        return
    cat = (section.get("catalog") or {}).get("name")
    raise UserError(
        f"{path or 'checkpoint'}: its classes {list(saved)}"
        + (f" (terrain catalog {cat!r})" if cat else "")
        + f" are not the data's {list(classes)}; pass the checkpoint's catalog and split "
        "(--data.init_args.terrains, --data.init_args.split) or a checkpoint trained on these"
    )
