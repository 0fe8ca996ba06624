"""A terrain's u → S map: two 1-D GPs (left and right PWM) on u = [v, ω], saved without pickle."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.control.gp import GaussianProcess, GPSettings
from vinet_lightning.errors import UserError

__all__ = ["TerrainGP"]

_FORMAT = "vinet_terrain_gp/1"


class TerrainGP:
    """S = gp(u): the PWM [left, right] that makes the robot move at u = [v, ω] on one terrain."""

    def __init__(self, terrain: str, left: GaussianProcess, right: GaussianProcess) -> None:
        self.terrain = terrain
        self.left = left
        self.right = right

    @classmethod
    def fit(
        cls, terrain: str, u: np.ndarray, pwm: np.ndarray, settings: GPSettings | None = None
    ) -> TerrainGP:
        """Fit both GPs on pairs u (n, 2) = measured [v, ω] and pwm (n, 2) = applied [left, right]."""
        u = np.asarray(u, dtype=float)
        pwm = np.asarray(pwm, dtype=float)
        if u.ndim != 2 or u.shape[1] != 2 or pwm.shape != u.shape:
            raise UserError(
                f"{terrain}: GP pairs need u (n, 2) and pwm (n, 2), got {u.shape} and {pwm.shape}"
            )
        left = GaussianProcess.fit(u, pwm[:, 0], settings, what=f"{terrain}, left PWM")
        right = GaussianProcess.fit(u, pwm[:, 1], settings, what=f"{terrain}, right PWM")
        return cls(terrain, left, right)

    def predict(
        self, u: np.ndarray, return_var: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Mean PWM (m, 2) and latent variance (m, 2) at inputs u (m, 2) (or one (2,) input)."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        ml, vl = self.left.predict(u, return_var)
        mr, vr = self.right.predict(u, return_var)
        mean = np.stack([ml, mr], 1)
        return mean, (np.stack([vl, vr], 1) if return_var else None)

    def pwm(self, u: np.ndarray) -> tuple[float, float]:
        """The command for one u = [v, ω]: the mean, clipped to the duty range [-1, 1]."""
        m, _ = self.predict(np.asarray(u, dtype=float)[None, :], return_var=False)
        left, right = np.clip(m[0], -1.0, 1.0)
        return float(left), float(right)

    def save(self, directory: str | os.PathLike[str]) -> Path:
        """Write ``gp.json`` (hyperparameters) and ``gp.npz`` (pairs) into ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        arrays = {}
        for side, gp in (("left", self.left), ("right", self.right)):
            arrays.update({f"{side}.{k}": v for k, v in gp.to_arrays().items()})
        with atomic_path(directory / "gp.npz") as tmp:
            with tmp.open("wb") as fh:
                np.savez(fh, **arrays)
        meta = {
            "format": _FORMAT,
            "terrain": self.terrain,
            "inputs": ["v", "w"],
            "outputs": ["pwm_left", "pwm_right"],
            "kernel": "sf2*exp(-0.5*sum(((a-b)/l)^2)) + sn2*delta",
            "pairs": len(self.left.x),
            "left": self.left.hyperparameters,
            "right": self.right.hyperparameters,
            "log_marginal_likelihood": {
                "left": self.left.log_marginal_likelihood(),
                "right": self.right.log_marginal_likelihood(),
            },
        }
        with atomic_path(directory / "gp.json") as tmp:
            tmp.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
        return directory

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> TerrainGP:
        """Read what :meth:`save` wrote (``allow_pickle=False``: a bundle can never run code)."""
        directory = Path(directory)
        meta_path, npz_path = directory / "gp.json", directory / "gp.npz"
        for p in (meta_path, npz_path):
            if not p.is_file():
                raise UserError(f"{p}: missing; is {directory} a controller bundle (nav fit)?")
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        if meta.get("format") != _FORMAT:
            raise UserError(f"{meta_path}: format {meta.get('format')!r}, expected {_FORMAT!r}")
        with np.load(npz_path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        gps = []
        for side in ("left", "right"):
            sub = {k.split(".", 1)[1]: v for k, v in arrays.items() if k.startswith(side + ".")}
            gps.append(GaussianProcess.from_arrays(sub))
        return cls(str(meta["terrain"]), gps[0], gps[1])
