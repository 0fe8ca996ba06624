"""What a VINet checkpoint says about itself: classes, catalog, label map, normalisation.

Read with ``torch.load(..., weights_only=True)`` (no code runs from the file). The registry
stores this card beside the checkpoint in every model version (``vinet.json`` and one small
JSON file per part), so a version can be understood without loading torch.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = ["CARD_FORMAT", "ModelCard", "read_checkpoint"]

CARD_FORMAT = "vinet_model_card/1"


@dataclass(frozen=True)
class ModelCard:
    """A checkpoint's self-description (see :func:`read_checkpoint`)."""

    class_names: list[str]
    catalog: dict[str, Any]
    #: where the catalog came from: ``checkpoint``, ``datamodule``, or an assumption (old files)
    catalog_source: str
    label_map: dict[str, str]
    label_table: str | None
    imu_mean: list[float]
    imu_std: list[float]
    imu_channels: int
    fingerprint: str | None
    mlflow_run_id: str | None
    net: dict[str, Any]
    checkpoint_sha256: str
    prep: dict[str, Any] | None = None
    terrain_names: list[str] = field(default_factory=list)

    def navigation_class(self, cls: str) -> str:
        """The controller that class ``cls`` selects: itself when it is a known terrain (a
        navigation class), else its navigation label (a ``cls11`` model's unknown terrains)."""
        if cls in self.catalog.get("known", ()):
            return cls
        return self.label_map.get(cls, cls)

    @property
    def controllers_needed(self) -> list[str]:
        """Navigation classes the model can select, in class order, each once."""
        out: list[str] = []
        for c in self.class_names:
            nav = self.navigation_class(c)
            if nav not in out:
                out.append(nav)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain data for ``vinet.json``."""
        return {"format": CARD_FORMAT, **asdict(self)}


def _catalog(section: dict, dm: dict, classes: list[str], where: str) -> tuple[dict, str]:
    from vinet_lightning.terrains import DEFAULT_CATALOG, TerrainCatalog, load_catalog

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


def read_checkpoint(path: str | Path) -> ModelCard:
    """The card of a checkpoint written by ``python -m vinet_lightning fit``; one UserError
    naming the file for anything else (missing, unreadable, another model's checkpoint)."""
    from vinet_lightning.lit.checkpoint import datamodule_state, read_checkpoint_dict
    from vinet_lightning.lit.checks import CHECKPOINT_KEY

    path = Path(path)
    where = f"checkpoint {path}"
    if not path.is_file():
        raise UserError(f"{where}: no such file")
    # weights only: a crafted checkpoint is one CheckpointRefused, nothing of it runs
    raw = read_checkpoint_dict(path, "checkpoint")
    section = raw.get(CHECKPOINT_KEY) if isinstance(raw, dict) else None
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
    catalog, source = _catalog(section, dm, classes, where)
    channels = int(dm.get("imu_channels") or net.get("imu_dims") or len(dm["imu_mean"]))
    prep = dm.get("prep") if isinstance(dm.get("prep"), dict) else None
    return ModelCard(
        class_names=classes,
        catalog=catalog,
        catalog_source=source,
        label_map=_label_map(dm, catalog, where),
        label_table=None if dm.get("label_table") is None else str(dm.get("label_table")),
        imu_mean=[float(v) for v in dm["imu_mean"]][:channels],
        imu_std=[float(v) for v in dm["imu_std"]][:channels],
        imu_channels=channels,
        fingerprint=None if dm.get("fingerprint") is None else str(dm["fingerprint"]),
        mlflow_run_id=section.get("mlflow_run_id"),
        net=dict(net),
        # a weights-only copy (a registered version) names the training's full checkpoint
        checkpoint_sha256=str(section.get("source_checkpoint_sha256") or sha256_file(path)),
        prep=prep,
        terrain_names=[str(t) for t in section.get("terrain_names") or classes],
    )
