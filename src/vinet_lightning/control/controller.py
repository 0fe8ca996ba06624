"""A terrain's controller: NMPC (eq. (4)) → u → GP → PWM, stored as one bundle directory."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.config import from_dict
from vinet_lightning.control.nmpc import NMPC, NMPCSettings, StepResult
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = ["TerrainController", "sha256_file", "verify_files"]

_FORMAT = "vinet_controller/1"


def verify_files(directory: str | os.PathLike[str], manifest: dict) -> None:
    """Check every file the manifest lists exists and matches its sha256 (when recorded);
    one UserError naming the file and what is wrong."""
    directory = Path(directory)
    sums = manifest.get("sha256") or {}
    for name in manifest.get("files", []):
        path = directory / name
        if not path.is_file():
            raise UserError(f"{path}: missing from the controller bundle; refit with nav fit")
        want = sums.get(name)
        if want and sha256_file(path) != want:
            raise UserError(
                f"{path}: sha256 differs from manifest.json (the file was changed or damaged "
                "after `nav fit`); refit or restore the bundle"
            )


class TerrainController:
    """The controller pre-trained on one known terrain (the paper's p_i)."""

    def __init__(self, terrain: str, gp: TerrainGP, nmpc: NMPC) -> None:
        self.terrain = terrain
        self.gp = gp
        self.nmpc = nmpc

    @classmethod
    def build(cls, terrain: str, gp: TerrainGP, settings: NMPCSettings) -> TerrainController:
        """Set up the NMPC with ``settings`` around a fitted GP."""
        return cls(terrain, gp, NMPC(settings, name=terrain).setup())

    def command(
        self, x0: np.ndarray, x_ref: np.ndarray, u_ref: np.ndarray
    ) -> tuple[tuple[float, float], StepResult]:
        """One step: the NMPC's u, then S = gp(u) (the PWM for this terrain)."""
        res = self.nmpc.step(x0, x_ref, u_ref)
        if res.status == "safe_stop" and not np.any(res.u):
            return (0.0, 0.0), res  # at rest: zero duty, not the GP's value at u = 0
        return self.gp.pwm(res.u), res

    def save(
        self,
        directory: str | os.PathLike[str],
        torchscript: bool = True,
        gp_variance: str = "none",
        gp_rank: int = 128,
    ) -> Path:
        """Write the bundle: gp.json + gp.npz (+ gp.pt TorchScript: float32 mean, and the
        variance if asked, see :func:`~vinet_lightning.control.gp_export.export_torchscript`),
        gp_casadi.casadi, nmpc.json (settings) and nmpc.casadi (``Function.save`` of the
        solver), manifest.json (files, sha256, the GP export's parity figures)."""
        from vinet_lightning.control.gp_export import casadi_gp_function, export_torchscript

        directory = Path(directory)
        with atomic_path(directory) as tmp:
            tmp.mkdir(parents=True)
            self.gp.save(tmp)
            files = ["gp.json", "gp.npz", "gp_casadi.casadi", "nmpc.json", "nmpc.casadi"]
            casadi_gp_function(self.gp).save(str(tmp / "gp_casadi.casadi"))
            gp_figs = None
            if torchscript:
                gp_figs = export_torchscript(self.gp, tmp / "gp.pt", gp_variance, gp_rank)
                files.append("gp.pt")
            (tmp / "nmpc.json").write_text(
                json.dumps(dataclasses.asdict(self.nmpc.settings), indent=2) + "\n", "utf-8"
            )
            self.nmpc.save(tmp / "nmpc.casadi")
            manifest = {
                "format": _FORMAT,
                "terrain": self.terrain,
                "files": sorted(files),
                "sha256": {f: sha256_file(tmp / f) for f in sorted(files)},
            }
            if gp_figs is not None:
                manifest["gp_export"] = gp_figs
            (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n", "utf-8")
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> TerrainController:
        """Read a bundle written by :meth:`save` (solver from its saved Function: no rebuild)."""
        directory = Path(directory)
        man = directory / "manifest.json"
        if not man.is_file():
            raise UserError(f"{directory}: not a controller bundle (no manifest.json); run nav fit")
        meta = json.loads(man.read_text("utf-8"))
        if meta.get("format") != _FORMAT:
            raise UserError(f"{man}: format {meta.get('format')!r}, expected {_FORMAT!r}")
        verify_files(directory, meta)
        settings = from_dict(
            NMPCSettings,
            json.loads((directory / "nmpc.json").read_text("utf-8")),
            str(directory / "nmpc.json"),
        )
        nmpc = NMPC.load(directory / "nmpc.casadi", settings, name=meta["terrain"])
        return cls(meta["terrain"], TerrainGP.load(directory), nmpc)
