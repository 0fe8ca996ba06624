"""The controllers record: what ``nav fit --out DIR`` writes and a model version and a bundle carry.

``DIR/controllers.json`` (:class:`ControllersRecord`, ``vinet_controllers/1``): the terrain
catalog the controllers were fitted for, the navigation classes present (in class order), each
one's measured tracking RMSE on its own terrain and how it was measured, and optionally the
per-terrain cost matrix ``C[terrain][controller]`` (RMSE and regret of each controller on each
terrain). ``DIR/<class>/`` (:class:`ControllerRecord`, ``vinet_controller/1``): the NMPC
settings (``nmpc.json``), the GP mean's parameters (``gp.json`` + ``gp.npz``, the GP's own
``vinet_terrain_gp/1``), the solver (``nmpc.casadi``) and ``manifest.json`` listing every file
with its sha256. One reader and one writer of each; bad input is one UserError naming the file
and the field.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.nmpc_settings import NMPCSettings
from vinet_lightning.atomic import atomic_write_text
from vinet_lightning.config import from_dict
from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = [
    "CONTROLLERS_FORMAT",
    "CONTROLLER_FORMAT",
    "INDEX",
    "MANIFEST",
    "NMPC_FILE",
    "ControllerRecord",
    "ControllersRecord",
    "CostMatrix",
]

CONTROLLERS_FORMAT = "vinet_controllers/1"
CONTROLLER_FORMAT = "vinet_controller/1"
INDEX = "controllers.json"  # the folder's record: catalog, classes, tracking, cost matrix
MANIFEST = "manifest.json"  # one controller's files and their sha256
NMPC_FILE = "nmpc.json"  # one controller's NMPC settings
_REFIT = "refit the controllers with `python -m vinet_lightning.nav fit`"


def _read_json(path: Path, what: str) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: unreadable {what} ({exc}); {_REFIT}") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: {what} is not a JSON object; {_REFIT}")
    return data


def _write_json(path: Path, doc: dict[str, Any]) -> Path:
    return atomic_write_text(path, json.dumps(doc, indent=2) + "\n")


@dataclass(frozen=True)
class ControllerRecord:
    """One navigation class's controller directory (``manifest.json`` + ``nmpc.json``)."""

    terrain: str
    nmpc: NMPCSettings
    files: tuple[str, ...]  # the files of the directory the robot reads, sorted
    sha256: dict[str, str] = field(default_factory=dict)  # file -> hex digest (all of files)
    gp_export: dict[str, Any] | None = None  # the TorchScript GP's parity figures (gp.pt)
    format: str = CONTROLLER_FORMAT

    def write(self, directory: str | os.PathLike[str]) -> ControllerRecord:
        """Write ``nmpc.json``, then ``manifest.json`` with the sha256 of every listed file as
        it is on disk now; returns the record with those digests."""
        d = Path(directory)
        _write_json(d / NMPC_FILE, dataclasses.asdict(self.nmpc))
        files = tuple(sorted(self.files))
        missing = [f for f in files if not (d / f).is_file()]
        if missing:
            raise UserError(f"{d}: cannot record missing file(s) {', '.join(missing)}")
        rec = dataclasses.replace(self, files=files, sha256={f: sha256_file(d / f) for f in files})
        _write_json(d / MANIFEST, rec.manifest())
        return rec

    def manifest(self) -> dict[str, Any]:
        """``manifest.json``'s content."""
        doc: dict[str, Any] = {
            "format": self.format,
            "terrain": self.terrain,
            "files": list(self.files),
            "sha256": dict(self.sha256),
        }
        if self.gp_export is not None:
            doc["gp_export"] = self.gp_export
        return doc

    @classmethod
    def read(
        cls, directory: str | os.PathLike[str], terrain: str | None = None
    ) -> ControllerRecord:
        """Read and check a controller directory: its format, its terrain (``terrain``: the one
        it must be for), every listed file present with its sha256, its NMPC settings."""
        d = Path(directory)
        man_path = d / MANIFEST
        if not man_path.is_file():
            raise UserError(f"{d}: not a controller directory (no {MANIFEST}); {_REFIT}")
        man = _read_json(man_path, "controller manifest")
        if man.get("format") != CONTROLLER_FORMAT:
            raise UserError(
                f"{man_path}: format {man.get('format')!r}, expected {CONTROLLER_FORMAT!r}"
            )
        if terrain is not None and man.get("terrain") != terrain:
            raise UserError(
                f"{man_path}: terrain: the controller is for {man.get('terrain')!r} but sits in "
                f"{d.name}/; the folder was rearranged — {_REFIT}"
            )
        files = man.get("files") or []
        sums = man.get("sha256") or {}
        if not isinstance(files, list) or not isinstance(sums, dict):
            raise UserError(f"{man_path}: `files` must list names and `sha256` map file -> digest")
        for name in sorted(set(files) | set(sums)):
            path = d / name
            if not path.is_file():
                raise UserError(f"{path}: missing (listed in {man_path.name}); {_REFIT}")
            want = str(sums.get(name) or "").lower()
            have = sha256_file(path) if want else ""
            if have != want:
                raise UserError(
                    f"{path}: sha256 {have[:16]}… does not match its manifest ({want[:16]}…); "
                    "the file was changed or damaged after `nav fit` — refit or restore the "
                    "controllers"
                )
        nmpc_path = d / NMPC_FILE
        if not nmpc_path.is_file():
            raise UserError(f"{nmpc_path}: missing; {_REFIT}")
        nmpc = from_dict(NMPCSettings, _read_json(nmpc_path, "NMPC settings"), str(nmpc_path))
        gp_export = man.get("gp_export")
        return cls(
            terrain=str(man.get("terrain")),
            nmpc=nmpc,
            files=tuple(str(f) for f in files),
            sha256={str(k): str(v) for k, v in sums.items()},
            gp_export=gp_export if isinstance(gp_export, dict) else None,
        )


@dataclass(frozen=True)
class CostMatrix:
    """``C[terrain][controller]``: each known controller's tracking RMSE (m) and navigation
    regret on each terrain (rows: terrains; columns: controllers)."""

    terrains: tuple[str, ...]
    controllers: tuple[str, ...]
    rmse: dict[str, dict[str, float]]
    regret: dict[str, dict[str, float]]

    def check(self, where: str) -> CostMatrix:
        """The matrix, after checking every row and column is there and every entry finite;
        one UserError naming ``where`` and the field."""
        for name in ("rmse", "regret"):
            table = getattr(self, name)
            if sorted(table) != sorted(self.terrains):
                raise UserError(
                    f"{where}.{name}: terrains {sorted(table)} do not match the matrix's "
                    f"terrains {sorted(self.terrains)}"
                )
            for t in self.terrains:
                row = table[t]
                if not isinstance(row, dict) or sorted(row) != sorted(self.controllers):
                    have = sorted(row) if isinstance(row, dict) else row
                    raise UserError(
                        f"{where}.{name}.{t}: controllers {have} do not match the matrix's "
                        f"controllers {sorted(self.controllers)}"
                    )
                for c, v in row.items():
                    if isinstance(v, bool) or not isinstance(v, (int, float)):
                        raise UserError(f"{where}.{name}.{t}.{c}: {v!r} is not a number")
                    if not math.isfinite(v):
                        raise UserError(f"{where}.{name}.{t}.{c}: {v!r} is not finite")
        return self


@dataclass(frozen=True)
class ControllersRecord:
    """A controllers folder's ``controllers.json``."""

    catalog: dict[str, Any]  # the terrain catalog (TerrainCatalog.to_dict()) fitted for
    terrains: tuple[str, ...]  # the navigation classes present, in class order
    tracking_rmse: dict[str, float] = field(default_factory=dict)  # own terrain, metres
    tracking_measured: dict[str, dict[str, Any]] = field(default_factory=dict)  # how
    cost: CostMatrix | None = None
    note: str | None = None
    format: str = CONTROLLERS_FORMAT

    def to_dict(self) -> dict[str, Any]:
        """``controllers.json``'s content (optional parts only when present)."""
        doc: dict[str, Any] = {
            "format": self.format,
            "catalog": self.catalog,
            "terrains": list(self.terrains),
        }
        if self.tracking_rmse:
            doc["tracking_rmse"] = dict(self.tracking_rmse)
        if self.tracking_measured:
            doc["tracking_measured"] = dict(self.tracking_measured)
        if self.cost is not None:
            doc["cost"] = {
                "terrains": list(self.cost.terrains),
                "controllers": list(self.cost.controllers),
                "rmse": self.cost.rmse,
                "regret": self.cost.regret,
            }
        if self.note is not None:
            doc["note"] = self.note
        return doc

    def write(self, root: str | os.PathLike[str]) -> Path:
        """``root/controllers.json`` (atomically), after checking the record."""
        path = Path(root) / INDEX
        self.check(str(path))
        return _write_json(path, self.to_dict())

    def check(self, where: str) -> ControllersRecord:
        """Tracking figures finite, the cost matrix complete and finite; UserError naming
        ``where`` and the field otherwise."""
        for t, v in self.tracking_rmse.items():
            if not math.isfinite(v):
                raise UserError(f"{where}: tracking_rmse.{t}: {v!r} is not finite")
        if self.cost is not None:
            self.cost.check(f"{where}: cost")
        return self

    @classmethod
    def from_dict(cls, doc: Any, where: str) -> ControllersRecord:
        """The record of ``controllers.json`` data; UserError naming ``where`` and the field."""
        if not isinstance(doc, dict):
            raise UserError(f"{where}: not a JSON object; {_REFIT}")
        if doc.get("format") != CONTROLLERS_FORMAT:
            raise UserError(
                f"{where}: format {doc.get('format')!r}, expected {CONTROLLERS_FORMAT!r}"
            )
        rmse: dict[str, float] = {}
        for t, v in (doc.get("tracking_rmse") or {}).items():
            try:  # an entry may be the tracking error's summary ({"overall": ...})
                rmse[str(t)] = float(v["overall"] if isinstance(v, dict) else v)
            except (TypeError, ValueError, KeyError):
                raise UserError(f"{where}: tracking_rmse.{t}: {v!r} is not a number") from None
        cost = doc.get("cost")
        if cost is not None:
            if not isinstance(cost, dict) or set(cost) != {
                "terrains",
                "controllers",
                "rmse",
                "regret",
            }:
                raise UserError(
                    f"{where}: cost: expected terrains, controllers, rmse and regret, got "
                    f"{sorted(cost) if isinstance(cost, dict) else cost!r}"
                )
            for part in ("rmse", "regret"):
                if not isinstance(cost[part], dict):
                    raise UserError(f"{where}: cost.{part}: expected terrain -> controller -> x")
            cost = CostMatrix(
                tuple(str(t) for t in cost["terrains"]),
                tuple(str(c) for c in cost["controllers"]),
                cost["rmse"],
                cost["regret"],
            )
        catalog = doc.get("catalog")
        rec = cls(
            catalog=catalog if isinstance(catalog, dict) else {},
            terrains=tuple(str(t) for t in doc.get("terrains") or []),
            tracking_rmse=rmse,
            tracking_measured=dict(doc.get("tracking_measured") or {}),
            cost=cost,
            note=doc.get("note"),
        )
        return rec.check(where)

    @classmethod
    def read(cls, root: str | os.PathLike[str]) -> ControllersRecord | None:
        """``root/controllers.json``, or None for a folder from before it was written."""
        path = Path(root) / INDEX
        if not path.is_file():
            return None
        return cls.from_dict(_read_json(path, INDEX), str(path))
