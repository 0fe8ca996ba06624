"""What the registry knows of a model: its typed description and its origin
(:class:`ModelRecord`), read from a checkpoint or from a registered version's files.

A checkpoint is read with ``torch.load(..., weights_only=True)`` (no code runs from the file). A
version stores the description once (``spec.json``: :class:`ModelDescription`) and its origin
beside it (``vinet.json``: :class:`ModelOrigin` and the controllers' summary), so it can be
understood without loading torch. Versions registered before (``vinet.json`` a
``vinet_model_card/1``, ``spec.json`` a ``vinet_perception_spec/1`` or absent) are migrated on
read.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.checkpoint_dict import (
    CHECKPOINT_KEY,
    datamodule_state,
    description_from_checkpoint,
    read_checkpoint_dict,
)
from vinet_lightning.artifacts.model import ModelDescription, describe_model, require_description
from vinet_lightning.artifacts.origin import ModelOrigin
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.hashing import sha256_file
from vinet_lightning.terrains import DEFAULT_CATALOG, TerrainCatalog, load_catalog

__all__ = [
    "CARD_FORMAT_1",
    "VERSION_FORMAT",
    "ModelRecord",
    "read_model_checkpoint",
    "read_version_record",
]

#: ``vinet.json`` of a version: the origin and the controllers' summary
VERSION_FORMAT = "vinet_version/2"
#: ``vinet.json`` of versions registered before: a model card (a copy of the description's
#: classes, catalog, label map, normalisation and net, with the origin's fields)
CARD_FORMAT_1 = "vinet_model_card/1"


@dataclass(frozen=True)
class ModelRecord:
    """A model as the registry holds it: what it is and where it came from."""

    model: ModelDescription
    origin: ModelOrigin
    #: the controllers' summary of a registered version (``BundleInfo.summary``), None without
    controllers: dict[str, Any] | None = field(default=None, compare=False)

    def version_json(self) -> dict[str, Any]:
        """Plain data for a version's ``vinet.json`` (the description goes to ``spec.json``)."""
        return {
            "format": VERSION_FORMAT,
            "origin": self.origin.to_dict(),
            "controllers": self.controllers,
        }


def _catalog(section: dict, dm: dict, classes: list[str], where: str) -> tuple[dict, str]:
    for src, value in (("checkpoint", section.get("catalog")), ("datamodule", dm.get("catalog"))):
        if isinstance(value, dict):
            try:
                return TerrainCatalog.from_dict(value, f"{where}: {src} catalog").to_dict(), src
            except UserError as exc:
                raise UserError(f"{where}: its terrain catalog is invalid ({exc})") from None
    # a checkpoint from before catalogs were saved: the paper's, when its classes are the paper's
    paper = load_catalog(DEFAULT_CATALOG)
    if classes in (list(paper.known), list(paper.classified)):
        warnings.warn(
            f"{where}: no terrain catalog in it (written before catalogs were saved); its classes "
            "are the paper's, so the paper catalog is assumed",
            stacklevel=3,
        )
        return paper.to_dict(), "assumed: paper (classes match)"
    if len(classes) < 2:
        raise UserError(f"{where}: has {len(classes)} class(es); a VINet classifies at least 2")
    warnings.warn(
        f"{where}: no terrain catalog in it and its classes {classes} are not the paper's; the "
        "registry records a catalog of its classes (retrain to embed the real one)",
        stacklevel=3,
    )
    return {
        "name": "classes_of_checkpoint",
        "known": list(classes),
        "unknown": [],
        "nav_only": [],
    }, "assumed: the checkpoint's classes"


def _label_map(dm: dict, catalog: dict, where: str) -> dict[str, str]:
    value = dm.get("label_map")
    if isinstance(value, dict):
        return {str(k): str(v) for k, v in value.items()}
    table = dm.get("label_table")
    if not table or table in ("synthetic", "unknown"):
        return {}
    # only for a checkpoint from before label maps were saved: deploy, which reads checkpoints
    # through this module, imports nothing of the data package otherwise
    from vinet_lightning.data.labels import load_label_table

    try:
        labels = load_label_table(table).labels
    except UserError as exc:
        warnings.warn(
            f"{where}: no label map in it and its label table is unreadable ({exc})", stacklevel=3
        )
        return {}
    known = set(catalog.get("known", ()))
    return {str(k): str(v) for k, v in labels.items() if k not in known}


def read_model_checkpoint(path: str | Path) -> ModelRecord:
    """The record of a checkpoint written by ``python -m vinet_lightning fit``; one UserError
    naming the file for anything else (missing, unreadable, another model's checkpoint, one
    without a model description)."""
    path = Path(path)
    where = f"checkpoint {path}"
    if not path.is_file():
        raise UserError(f"{where}: no such file")
    # weights only: a crafted checkpoint is one CheckpointRefused, nothing of it runs
    raw = read_checkpoint_dict(path, "checkpoint")
    section = raw.get(CHECKPOINT_KEY)
    if not isinstance(section, dict) or not isinstance(raw.get("state_dict"), dict):
        raise UserError(
            f"{where}: not a VINet checkpoint (no {CHECKPOINT_KEY!r} section and state_dict); it "
            "was written by another model — pass one saved by `python -m vinet_lightning fit`"
        )
    dm = datamodule_state(raw)
    if dm is None:
        raise UserError(
            f"{where}: has no IMU normalisation (datamodule imu_mean/imu_std); a registered "
            "model must carry its train-split statistics — use a checkpoint of a fit with a "
            "datamodule (vinet_lightning.data.VINetDataModule)"
        )
    net = section.get("net")
    classes = section.get("class_names") or dm.get("class_names")
    if not isinstance(net, dict) or not classes:
        raise UserError(f"{where}: its {CHECKPOINT_KEY!r} section lacks net settings or classes")
    classes = [str(c) for c in classes]
    if len(classes) != int(net.get("num_classes", len(classes))):
        raise UserError(
            f"{where}: {len(classes)} class names but the net has {net.get('num_classes')} outputs"
        )
    try:
        model = require_description(description_from_checkpoint(raw, where), where)
    except ConfigError as exc:
        raise UserError(str(exc)) from None
    catalog, source = _catalog(section, dm, classes, where)  # checked; assumed when absent
    if not model.catalog or not model.label_map:
        # a checkpoint from before catalogs/label maps were saved: the assumed ones, once
        model = dataclasses.replace(
            model,
            catalog=dict(model.catalog) or catalog,
            label_map=dict(model.label_map) or _label_map(dm, catalog, where),
        )
    origin = ModelOrigin(
        # a weights-only copy (a registered version) names the training's full checkpoint
        checkpoint_sha256=str(section.get("source_checkpoint_sha256") or sha256_file(path)),
        mlflow_run_id=section.get("mlflow_run_id"),
        data_fingerprint=None if dm.get("fingerprint") is None else str(dm["fingerprint"]),
        label_table=None if dm.get("label_table") is None else str(dm.get("label_table")),
        catalog_source=source,
    )
    return ModelRecord(model, origin)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: unreadable ({exc})") from None


def read_version_record(arts: str | Path) -> ModelRecord:
    """The record of a registered version's artifacts folder (``spec.json`` + ``vinet.json``).

    Versions registered before this format are migrated: a ``vinet_model_card/1`` card gives
    the origin's fields, and without ``spec.json`` its description is derived from the card's
    net, preprocessing and normalisation. One UserError naming the file for anything else."""
    arts = Path(arts)
    card_path, spec_path = arts / "vinet.json", arts / "spec.json"
    if not card_path.is_file():
        raise UserError(
            f"{card_path}: missing; the version was not made by "
            "`python -m vinet_lightning.registry register`"
        )
    card = _read_json(card_path)
    fmt = card.get("format") if isinstance(card, dict) else None
    try:
        if fmt == VERSION_FORMAT:
            origin = ModelOrigin.from_dict(card.get("origin"), f"{card_path}: origin")
        elif fmt == CARD_FORMAT_1:
            origin = ModelOrigin(
                checkpoint_sha256=str(card["checkpoint_sha256"]),
                mlflow_run_id=card.get("mlflow_run_id"),
                data_fingerprint=card.get("fingerprint"),
                label_table=card.get("label_table"),
                catalog_source=str(card.get("catalog_source") or "checkpoint"),
            )
        else:
            raise UserError(
                f"{card_path}: format {fmt!r} is not one this code reads ({VERSION_FORMAT}, "
                f"{CARD_FORMAT_1}); a newer vinet_lightning registered it: upgrade"
            )
        if spec_path.is_file():
            model = ModelDescription.from_dict(_read_json(spec_path), str(spec_path))
        elif fmt == CARD_FORMAT_1:
            model = _model_of_card(card, str(card_path))
        else:
            raise UserError(f"{spec_path}: missing (the version's model description)")
    except (ConfigError, KeyError) as exc:
        raise UserError(f"{card_path}: {exc}") from None
    return ModelRecord(model, origin, card.get("controllers"))


def _model_of_card(card: dict[str, Any], where: str) -> ModelDescription:
    """The description of an old version that has only its card (before ``spec.json``)."""
    dm = {
        "prep": card.get("prep"),
        "imu_channels": card.get("imu_channels"),
        "imu_mean": card.get("imu_mean"),
        "imu_std": card.get("imu_std"),
        "label_map": card.get("label_map"),
        "class_names": card.get("class_names"),
    }
    section = {k: card.get(k) for k in ("class_names", "terrain_names", "catalog")}
    return describe_model(dict(card.get("net") or {}), section, dm, where)
