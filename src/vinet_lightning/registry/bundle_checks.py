"""A controller bundle checked against the model it is registered with.

A bundle (``python -m vinet_lightning.nav fit --out DIR``) is ``DIR/controllers.json``
(``vinet_controllers/1``: the catalog it was fitted for, its terrains, their tracking RMSE when
measured) and one ``vinet_controller/1`` directory per known terrain. The model needs a
controller for every navigation class it can select; each controller's manifest lists its
files and (newer bundles) their sha256, which are verified; each controller must load.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.controllers import ControllerRecord, ControllersRecord
from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.errors import UserError

__all__ = ["BundleInfo", "check_bundle", "copy_bundle"]


@dataclass(frozen=True)
class BundleInfo:
    """What :func:`check_bundle` found: the controllers the model needs, checked."""

    root: Path
    terrains: list[str]
    #: catalog name of controllers.json, or None for a bundle from before it was written
    catalog: str | None
    tracking_rmse: dict[str, float] = field(default_factory=dict)
    #: files whose sha256 was verified, per terrain (0 for manifests without sha256)
    verified: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Plain data for the version's ``vinet.json`` and its tags."""
        return {
            "terrains": self.terrains,
            "catalog": self.catalog,
            "tracking_rmse": self.tracking_rmse,
            "sha256_verified": self.verified,
            "notes": self.notes,
        }


def _same_catalog(a: dict, b: dict) -> bool:
    return all(list(a.get(k) or []) == list(b.get(k) or []) for k in ("known", "unknown"))


def check_bundle(root: str | Path, model: ModelDescription, load: bool = True) -> BundleInfo:
    """Check the bundle ``root`` for the model described by ``model``; one UserError naming the
    missing class, the other catalog, or the file that fails its check. ``load`` also loads
    each controller (GP + saved NMPC solver), the strongest check of files without sha256."""
    root = Path(root)
    if not root.is_dir():
        raise UserError(
            f"--controllers {root}: no such directory; fit the bundle with "
            "`python -m vinet_lightning.nav fit --out DIR`"
        )
    notes: list[str] = []
    rmse: dict[str, float] = {}
    catalog_name = None
    listed: list[str] | None = None
    index = ControllersRecord.read(root)  # format, tracking figures and cost matrix checked
    if index is not None:
        cat = index.catalog
        if cat:
            catalog_name = str(cat.get("name"))
            if not _same_catalog(cat, model.catalog):
                raise UserError(
                    f"--controllers {root}: fitted for terrain catalog {cat.get('name')!r} "
                    f"(known {list(cat.get('known') or [])}), but the model's catalog is "
                    f"{model.catalog.get('name')!r} (known {list(model.catalog.get('known') or [])});"
                    " fit controllers for the model's catalog (nav fit --terrains CATALOG)"
                )
        listed = list(index.terrains)
        rmse = dict(index.tracking_rmse)
    else:
        notes.append("no controllers.json (a bundle from before it was written): catalog unchecked")
    needed = model.controllers_needed
    found = sorted(p.name for p in root.iterdir() if (p / "manifest.json").is_file())
    for cls in model.class_names:
        nav = model.navigation_class(cls)
        if nav not in found or (listed is not None and nav not in listed):
            via = f" (navigation class of {cls})" if nav != cls else ""
            raise UserError(
                f"--controllers {root}: no controller for class {nav!r}{via}, which the model "
                f"predicts (bundle has: {', '.join(found) or 'none'}); fit it with "
                "`python -m vinet_lightning.nav fit` or pass the bundle fitted with this model"
            )
    # each controller's format, terrain, files and their sha256: the number of files verified
    verified = {t: len(ControllerRecord.read(root / t, t).sha256) for t in needed}
    if not any(verified.values()):
        notes.append("no sha256 in the manifests (an older bundle): files checked by loading")
    if load:
        from vinet_lightning.control.controller import TerrainController

        for t in needed:
            try:
                TerrainController.load(root / t)
            except UserError:
                raise
            except Exception as exc:
                first = " ".join(str(exc).split())[:240]  # casadi's messages span lines
                raise UserError(
                    f"{root / t}: the controller does not load ({type(exc).__name__}: {first}); "
                    "refit it with nav fit"
                ) from None
    return BundleInfo(root, needed, catalog_name, rmse, verified, notes)


def copy_bundle(info: BundleInfo, dst: Path, model: ModelDescription) -> Path:
    """Copy the needed controllers (and controllers.json, or one written for an old bundle)
    into ``dst``."""
    dst.mkdir(parents=True)
    for t in info.terrains:
        shutil.copytree(info.root / t, dst / t)
    src = info.root / "controllers.json"
    if src.is_file():
        shutil.copy2(src, dst / "controllers.json")
    else:
        note = "written by the registry for a bundle without controllers.json"
        ControllersRecord(dict(model.catalog), tuple(info.terrains), note=note).write(dst)
    return dst
