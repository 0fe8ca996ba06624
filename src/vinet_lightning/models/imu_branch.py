"""The IMU branch: H = [I_imu; S] (B, D, 6+m) → attention + denoising → linear + BN → F_imu."""

from __future__ import annotations

import torch
from torch import nn

from vinet_lightning.models.imu_attention import IMUAttention

__all__ = ["IMUBranch"]


class IMUBranch(nn.Module):
    """IMU (+PWM) window (B, D, C) → F_imu (B, d) (paper, "IMU Denoising").

    After eq. (2)/(3), a per-step Linear → BN → ReLU mixes the attended features, the steps are
    flattened (B, keep · h), and Linear → BN maps them to the shared dimension d ("a few linear
    layers with batch normalization and flattening").
    """

    def __init__(
        self,
        imu_dims: int = 8,
        window: int = 60,
        keep: int = 50,
        attn_dim: int = 64,
        hidden: int = 32,
        shared_dim: int = 256,
    ) -> None:
        super().__init__()
        self.imu_dims = imu_dims
        self.window = window
        self.attention = IMUAttention(imu_dims, attn_dim, window, keep)
        self.step = nn.Linear(attn_dim, hidden)
        self.step_bn = nn.BatchNorm1d(hidden)
        self.out = nn.Sequential(nn.Linear(keep * hidden, shared_dim), nn.BatchNorm1d(shared_dim))

    def forward(self, imu: torch.Tensor) -> torch.Tensor:
        """(B, D, C) normalised IMU (+PWM) window → F_imu (B, d)."""
        f = self.attention(imu)  # (B, keep, e)
        f = self.step(f)  # (B, keep, h)
        # BN over the channel axis, shared by all time steps
        f = torch.relu(self.step_bn(f.transpose(1, 2)))  # (B, h, keep)
        f = torch.flatten(f.transpose(1, 2), 1)  # (B, keep * h), step-major
        return self.out(f)
