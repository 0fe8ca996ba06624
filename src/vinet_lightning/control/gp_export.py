"""The terrain GP as a TorchScript module and as a casadi Function, both matching the numpy one."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.control.terrain_gp import TerrainGP

__all__ = ["casadi_gp_function", "export_torchscript", "torch_gp_module"]


def torch_gp_module(gp: TerrainGP, with_variance: bool = True):
    """A scripted ``forward(u (B,2) float64) -> (mean (B,2), var (B,2))`` of both GPs.

    Without variance the module drops the two n×n Cholesky factors (n² doubles each) and
    returns zeros as the variance: the controller only needs the mean.
    """
    import torch

    class TerrainGPModule(torch.nn.Module):
        """Closed-form posterior mean and latent variance of the left and right PWM GPs."""

        def __init__(self) -> None:
            super().__init__()
            sides = (gp.left, gp.right)
            self.register_buffer("x", torch.as_tensor(gp.left.x))  # (n, 2), shared by both GPs
            self.register_buffer(
                "inv_ls", torch.as_tensor(np.stack([1.0 / g.length_scales for g in sides]))
            )  # (2, d)
            self.register_buffer("alpha", torch.as_tensor(np.stack([g.alpha for g in sides])))
            self.register_buffer(
                "scalars",
                torch.as_tensor(
                    np.array([[g.signal_var, g.noise_var, g.mean] for g in sides], dtype=float)
                ),
            )  # (2, 3): σ_f², σ_n², mean
            chol = np.stack([g.chol for g in sides]) if with_variance else np.zeros((2, 0, 0))
            self.register_buffer("chol", torch.as_tensor(chol))  # (2, n, n) lower
            self.with_variance = with_variance

        def forward(self, u: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            u = u.to(self.x.dtype)
            means = []
            variances = []
            for j in range(2):
                a = u * self.inv_ls[j]
                b = self.x * self.inv_ls[j]
                d2 = (a * a).sum(1, keepdim=True) + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
                ks = self.scalars[j, 0] * torch.exp(-0.5 * torch.clamp(d2, min=0.0))  # (B, n)
                means.append(self.scalars[j, 2] + ks @ self.alpha[j])
                if self.with_variance:
                    v = torch.linalg.solve_triangular(self.chol[j], ks.T, upper=False)
                    variances.append(torch.clamp(self.scalars[j, 0] - (v * v).sum(0), min=0.0))
                else:
                    variances.append(torch.zeros_like(means[-1]))
            return torch.stack(means, 1), torch.stack(variances, 1)

    if not np.array_equal(gp.left.x, gp.right.x):
        raise ValueError("left and right GPs must share their training inputs")
    with warnings.catch_warnings():  # torch 2.x: "jit.script is deprecated"; it is our format
        warnings.simplefilter("ignore", FutureWarning)
        return torch.jit.script(TerrainGPModule())


def export_torchscript(
    gp: TerrainGP, path: str | os.PathLike[str], with_variance: bool = True
) -> Path:
    """Save :func:`torch_gp_module` to ``path`` (atomically)."""
    import torch

    module = torch_gp_module(gp, with_variance)
    with atomic_path(path) as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        torch.jit.save(module, str(tmp))
    return Path(path)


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
