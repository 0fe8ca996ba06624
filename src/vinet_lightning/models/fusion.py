"""Fusing F_img and F_imu: a learned weight per channel, or concatenation (ablation)."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["ConcatFusion", "LearnedWeightFusion"]


class LearnedWeightFusion(nn.Module):
    """F = σ(α) ⊙ F_img + (1 − σ(α)) ⊙ F_imu, with α ∈ R^d learned ("a learnable weight for
    each channel"). Choice: a convex combination (sigmoid gate, α = 0 → equal weights) keeps the
    fused feature in the shared embedding space that eq. (6) pulls both branches into."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.alpha = nn.Parameter(torch.zeros(dim))
        self.out_dim = dim

    def forward(self, f_img: torch.Tensor, f_imu: torch.Tensor) -> torch.Tensor:
        """(B, d), (B, d) → (B, d)."""
        w = torch.sigmoid(self.alpha)
        return w * f_img + (1.0 - w) * f_imu


class ConcatFusion(nn.Module):
    """[F_img; F_imu] (B, 2d): the ablation without learned weighting."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.out_dim = 2 * dim

    def forward(self, f_img: torch.Tensor, f_imu: torch.Tensor) -> torch.Tensor:
        """(B, d), (B, d) → (B, 2d)."""
        return torch.cat([f_img, f_imu], dim=1)
