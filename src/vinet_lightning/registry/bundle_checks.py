"""A controller bundle checked against the model it is registered with.

A bundle (``python -m vinet_lightning.nav fit --out DIR``) is ``DIR/controllers.json``
(``vinet_controllers/1``: the catalog it was fitted for, its terrains, their tracking RMSE when
measured) and one ``vinet_controller/1`` directory per known terrain. The model needs a
controller for every navigation class it can select; each controller's manifest lists its
files and (newer bundles) their sha256, which are verified; each controller must load.
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = ["BUNDLE_FORMAT", "CONTROLLER_FORMAT", "BundleInfo", "check_bundle", "copy_bundle"]

BUNDLE_FORMAT = "vinet_controllers/1"
CONTROLLER_FORMAT = "vinet_controller/1"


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


def _read_json(path: Path, what: str) -> dict:
    try:
        data = json.loads(path.read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise UserError(
            f"{path}: unreadable {what} ({exc}); refit the bundle with nav fit"
        ) from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: {what} is not a JSON object; refit the bundle with nav fit")
    return data


def _same_catalog(a: dict, b: dict) -> bool:
    return all(list(a.get(k) or []) == list(b.get(k) or []) for k in ("known", "unknown"))


def _check_controller(d: Path, terrain: str) -> int:
    """Manifest format, terrain, files present and their sha256; returns files verified."""
    man_path = d / "manifest.json"
    if not man_path.is_file():
        raise UserError(f"{d}: not a controller directory (no manifest.json); refit with nav fit")
    man = _read_json(man_path, "controller manifest")
    if man.get("format") != CONTROLLER_FORMAT:
        raise UserError(f"{man_path}: format {man.get('format')!r}, expected {CONTROLLER_FORMAT!r}")
    if man.get("terrain") != terrain:
        raise UserError(
            f"{man_path}: the controller is for terrain {man.get('terrain')!r} but sits in "
            f"{d.name}/; the bundle was rearranged — refit it with nav fit"
        )
    files = man.get("files") or []
    missing = [f for f in files if not (d / f).is_file()]
    if missing:
        raise UserError(f"{d}: file(s) {', '.join(missing)} listed in manifest.json are missing")
    sums = man.get("sha256") or {}
    if not isinstance(sums, dict):
        raise UserError(f"{man_path}: `sha256` must map file -> hex digest")
    for name, want in sorted(sums.items()):
        f = d / name
        if not f.is_file():
            raise UserError(f"{f}: missing (its sha256 is in {man_path.name})")
        have = sha256_file(f)
        if have != str(want).lower():
            raise UserError(
                f"{f}: sha256 {have[:16]}… does not match its manifest ({str(want)[:16]}…); the "
                "file was changed or damaged after nav fit — refit or restore the bundle"
            )
    return len(sums)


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
    index_path = root / "controllers.json"
    rmse: dict[str, float] = {}
    catalog_name = None
    listed: list[str] | None = None
    if index_path.is_file():
        index = _read_json(index_path, "controllers.json")
        if index.get("format") != BUNDLE_FORMAT:
            raise UserError(
                f"{index_path}: format {index.get('format')!r}, expected {BUNDLE_FORMAT!r}"
            )
        cat = index.get("catalog")
        if isinstance(cat, dict):
            catalog_name = str(cat.get("name"))
            if not _same_catalog(cat, model.catalog):
                raise UserError(
                    f"--controllers {root}: fitted for terrain catalog {cat.get('name')!r} "
                    f"(known {list(cat.get('known') or [])}), but the model's catalog is "
                    f"{model.catalog.get('name')!r} (known {list(model.catalog.get('known') or [])});"
                    " fit controllers for the model's catalog (nav fit --terrains CATALOG)"
                )
        listed = [str(t) for t in index.get("terrains") or []]
        for t, v in (index.get("tracking_rmse") or {}).items():
            try:
                rmse[str(t)] = float(v["overall"] if isinstance(v, dict) else v)
            except (TypeError, ValueError, KeyError):
                raise UserError(f"{index_path}: tracking_rmse.{t} is not a number") from None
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
    verified = {t: _check_controller(root / t, t) for t in needed}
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
    bad = {t: v for t, v in rmse.items() if not math.isfinite(v)}
    if bad:
        raise UserError(f"{index_path}: tracking_rmse of {', '.join(bad)} is not finite")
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
        index = {
            "format": BUNDLE_FORMAT,
            "catalog": model.catalog,
            "terrains": info.terrains,
            "note": "written by the registry for a bundle without controllers.json",
        }
        (dst / "controllers.json").write_text(json.dumps(index, indent=2) + "\n", "utf-8")
    return dst
