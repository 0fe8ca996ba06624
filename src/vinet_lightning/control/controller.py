"""A terrain's controller: NMPC (eq. (4)) → u → GP → PWM, stored as one bundle directory."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vinet_lightning.artifacts.controllers import ControllerRecord
from vinet_lightning.artifacts.nmpc_settings import NMPCSettings
from vinet_lightning.atomic import atomic_path
from vinet_lightning.control.nmpc import NMPC, StepResult
from vinet_lightning.control.terrain_gp import TerrainGP

__all__ = ["TerrainController"]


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
            files = ["gp.json", "gp.npz", "gp_casadi.casadi", "nmpc.casadi"]
            casadi_gp_function(self.gp).save(str(tmp / "gp_casadi.casadi"))
            gp_figs = None
            if torchscript:
                gp_figs = export_torchscript(self.gp, tmp / "gp.pt", gp_variance, gp_rank)
                files.append("gp.pt")
            files.append("nmpc.json")
            self.nmpc.save(tmp / "nmpc.casadi")
            ControllerRecord(
                self.terrain, self.nmpc.settings, tuple(files), gp_export=gp_figs
            ).write(tmp)
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> TerrainController:
        """Read a bundle written by :meth:`save` (solver from its saved Function: no rebuild)."""
        directory = Path(directory)
        rec = ControllerRecord.read(directory)  # format, files and their sha256, NMPC settings
        nmpc = NMPC.load(directory / "nmpc.casadi", rec.nmpc, name=rec.terrain)
        return cls(rec.terrain, TerrainGP.load(directory), nmpc)
