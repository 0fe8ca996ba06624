"""The terrain GP as a TorchScript module and as a casadi Function, both matching the numpy one.

The TorchScript module is lean by default: float32 weights and inputs, the posterior mean only
(what the controller uses: S = gp(u)); the variance is optional, exact (two n×n Cholesky
factors: tens of MB for a few thousand pairs) or low-rank (the r leading eigenpairs of K: n×r
per side). How far each output is from the float64 GP is measured at export on a grid over the
training inputs and recorded with its tolerance (:func:`export_torchscript`); a GP whose float32
mean is beyond :data:`MEAN_TOL_F32` (an ill-conditioned fit: huge alternating weights) is
exported in float64 instead, and the figures say so.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.errors import UserError

__all__ = ["MEAN_TOL_F32", "VARIANCES", "casadi_gp_function", "export_torchscript",
           "gp_parity", "torch_gp_module"]  # fmt: skip

VARIANCES = ("none", "exact", "lowrank")
#: PWM (duty, range ±1): float32 mean against the float64 GP; measured figures are recorded
MEAN_TOL_F32 = 1e-4
MEAN_TOL_F64 = 1e-9
#: variance, relative to σ_f², against the float64 GP's (low-rank: the truncation's error too)
VAR_TOL_REL = {
    ("exact", "float32"): 1e-3,
    ("lowrank", "float32"): 1e-2,
    ("exact", "float64"): 1e-9,
    ("lowrank", "float64"): 1e-2,
}


def _lowrank(g, rank: int) -> np.ndarray:
    """W (n, r) with kᵀK⁻¹k ≈ ‖Wᵀk‖²: the r largest eigenpairs of K (smooth k lies there)."""
    k = g.chol @ g.chol.T
    lam, q = np.linalg.eigh(k)
    keep = np.argsort(lam)[::-1][: min(rank, len(lam))]
    return q[:, keep] / np.sqrt(lam[keep])


def torch_gp_module(gp: TerrainGP, variance: str = "none", rank: int = 128, dtype: str = "float32"):
    """A scripted ``forward(u (B,2)) -> (mean (B,2), var (B,2))`` of both GPs, in ``dtype``.

    ``variance``: ``none`` (zeros as the variance), ``exact`` (the Cholesky factors) or
    ``lowrank`` (rank ``rank``). Inputs of any float dtype are cast to the module's.
    """
    import torch

    if variance not in VARIANCES:
        raise UserError(f"GP variance {variance!r}: choose one of {', '.join(VARIANCES)}")
    if dtype not in ("float32", "float64"):
        raise UserError(f"GP dtype {dtype!r}: float32 or float64")
    if not np.array_equal(gp.left.x, gp.right.x):
        raise ValueError("left and right GPs must share their training inputs")
    sides = (gp.left, gp.right)
    if variance == "exact":
        factors = np.stack([g.chol for g in sides])  # (2, n, n) lower
    elif variance == "lowrank":
        factors = np.stack([_lowrank(g, rank) for g in sides])  # (2, n, r)
    else:
        factors = np.zeros((2, 0, 0))
    mode = {"none": 0, "exact": 1, "lowrank": 2}[variance]
    dtype = getattr(torch, dtype)

    class TerrainGPModule(torch.nn.Module):
        """Closed-form posterior mean and latent variance of the left and right PWM GPs."""

        def __init__(self) -> None:
            super().__init__()
            # (2, n, 2): training inputs pre-scaled by each side's length scales
            xs = np.stack([g.x / g.length_scales for g in sides])
            self.register_buffer("xs", torch.as_tensor(xs, dtype=dtype))
            inv_ls = np.stack([1.0 / g.length_scales for g in sides])  # (2, d)
            self.register_buffer("inv_ls", torch.as_tensor(inv_ls, dtype=dtype))
            self.register_buffer(
                "alpha", torch.as_tensor(np.stack([g.alpha for g in sides]), dtype=dtype)
            )
            self.register_buffer(
                "scalars",
                torch.as_tensor(np.array([[g.signal_var, g.mean] for g in sides]), dtype=dtype),
            )  # (2, 2): σ_f², mean
            self.register_buffer("factors", torch.as_tensor(factors, dtype=dtype))
            self.mode = mode

        def forward(self, u: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            u = u.to(self.xs.dtype)
            means = []
            variances = []
            for j in range(2):
                # direct differences (not |a|²+|b|²-2ab): no cancellation in float32
                diff = (u * self.inv_ls[j])[:, None, :] - self.xs[j][None, :, :]  # (B, n, d)
                ks = self.scalars[j, 0] * torch.exp(-0.5 * (diff * diff).sum(2))  # (B, n)
                means.append(self.scalars[j, 1] + ks @ self.alpha[j])
                if self.mode == 1:
                    v = torch.linalg.solve_triangular(self.factors[j], ks.T, upper=False)
                    variances.append(torch.clamp(self.scalars[j, 0] - (v * v).sum(0), min=0.0))
                elif self.mode == 2:
                    v = ks @ self.factors[j]  # (B, r)
                    variances.append(torch.clamp(self.scalars[j, 0] - (v * v).sum(1), min=0.0))
                else:
                    variances.append(torch.zeros_like(means[-1]))
            return torch.stack(means, 1), torch.stack(variances, 1)

    with warnings.catch_warnings():  # torch 2.x: "jit.script is deprecated"; it is our format
        warnings.simplefilter("ignore", FutureWarning)
        return torch.jit.script(TerrainGPModule())


def _grid(gp: TerrainGP, n: int = 21) -> np.ndarray:
    lo, hi = gp.left.x.min(0), gp.left.x.max(0)
    vv, ww = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    return np.stack([vv.ravel(), ww.ravel()], 1)


def gp_parity(gp: TerrainGP, module, variance: str, dtype: str) -> dict[str, object]:
    """How far ``module`` is from the float64 GP on a 21×21 grid over the training inputs: max
    |Δmean| (PWM) and, with a variance, max |Δvar| relative to σ_f²; with their tolerances."""
    import torch

    u = _grid(gp)
    mean, var = gp.predict(u, return_var=variance != "none")
    with torch.no_grad():
        tm, tv = module(torch.as_tensor(u))
    out: dict[str, object] = {
        "dtype": dtype,
        "variance": variance,
        "grid": "21x21 over the training inputs",
        "mean_max_abs_diff": float(np.abs(tm.double().numpy() - mean).max()),
        "mean_tolerance": MEAN_TOL_F32 if dtype == "float32" else MEAN_TOL_F64,
    }
    if variance != "none":
        sf2 = np.array([gp.left.signal_var, gp.right.signal_var])
        out["variance_max_rel_diff"] = float((np.abs(tv.double().numpy() - var) / sf2).max())
        out["variance_tolerance_rel"] = VAR_TOL_REL[(variance, dtype)]
    return out


def export_torchscript(
    gp: TerrainGP, path: str | os.PathLike[str], variance: str = "none", rank: int = 128
) -> dict[str, object]:
    """Save :func:`torch_gp_module` to ``path`` (atomically) after checking it against the
    float64 GP (:func:`gp_parity`): float32, or float64 when the float32 mean is beyond its
    tolerance. Returns the parity figures (for the manifests); a variance beyond its tolerance
    is an error, and nothing is written."""
    import torch

    module = torch_gp_module(gp, variance, rank, "float32")
    figs = gp_parity(gp, module, variance, "float32")
    if not figs["mean_max_abs_diff"] <= figs["mean_tolerance"]:
        f32 = figs["mean_max_abs_diff"]
        module = torch_gp_module(gp, variance, rank, "float64")
        figs = gp_parity(gp, module, variance, "float64")
        figs["float32_mean_max_abs_diff"] = f32  # why it is float64
    if variance == "lowrank":
        figs["rank"] = int(module.factors.shape[2])
    if not figs["mean_max_abs_diff"] <= figs["mean_tolerance"]:
        raise UserError(
            f"{gp.terrain}: the exported GP mean differs from the fitted GP by "
            f"{figs['mean_max_abs_diff']:.3e} PWM (> {figs['mean_tolerance']:g})"
        )
    rel = figs.get("variance_max_rel_diff")
    if rel is not None and not rel <= figs["variance_tolerance_rel"]:
        raise UserError(
            f"{gp.terrain}: the {variance} GP variance differs from float64 by "
            f"{rel:.3e} of σ_f² (> {figs['variance_tolerance_rel']:g}); use a larger "
            "rank or the exact variance"
        )
    with atomic_path(path) as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        torch.jit.save(module, str(tmp))
    return figs


def casadi_gp_function(gp: TerrainGP, name: str = "gp_pwm"):
    """``Function(name, [u (2x1)], [pwm (2x1)])``: the GP means as a casadi expression (MX)."""
    import casadi as ca

    u = ca.MX.sym("u", 2)
    outs = []
    for g in (gp.left, gp.right):
        xs = ca.DM(g.x / g.length_scales)  # (n, 2) pre-scaled training inputs
        us = u / ca.DM(g.length_scales)
        diff = xs - ca.repmat(us.T, xs.shape[0], 1)
        ks = g.signal_var * ca.exp(-0.5 * ca.sum2(diff * diff))  # (n, 1)
        outs.append(g.mean + ca.mtimes(ks.T, ca.DM(g.alpha)))
    return ca.Function(name, [u], [ca.vertcat(*outs)], ["u"], ["pwm"])
