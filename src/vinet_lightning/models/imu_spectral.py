"""A spectral IMU encoder: short-time spectra of every channel (Hamming window) → a small CNN.

An alternative to the paper's attention encoder (eq. 2-3) for the IMU branch, selected with
``VINetConfig.imu_encoder = "spectral"``. Vibration that tells terrains apart lives in frequency
bands more than in the phase of single time steps; the BorealTC baselines (LaRocque et al., IROS
2024) classify such multichannel spectrograms with a CNN. This module computes them inside the
network, so the input stays the normalised (B, D, C) window and the deployed model (TorchScript,
ONNX) needs nothing else: framing is an ``unfold``, the DFT two fixed matrix products.
"""

from __future__ import annotations

import math

import torch
from torch import nn

__all__ = ["SpectralIMUEncoder", "spectral_shape"]


def spectral_shape(window: int, frame: int, hop: int) -> tuple[int, int]:
    """(frequency bins, frames) of the short-time spectrum of a ``window``-step signal."""
    if not 2 <= frame <= window:
        raise ValueError(f"spectral frame must be in [2, window={window}], got {frame}")
    if hop < 1:
        raise ValueError(f"spectral hop must be positive, got {hop}")
    return frame // 2 + 1, 1 + (window - frame) // hop


class SpectralIMUEncoder(nn.Module):
    """(B, D, C) normalised window → F_imu (B, d).

    1. Frames of ``frame`` steps every ``hop`` steps, each multiplied by a Hamming window.
    2. The magnitude of the one-sided DFT of each frame, ``log1p``-compressed: (B, C, F, T)
       with ``F = frame // 2 + 1`` bins and ``T = 1 + (D - frame) // hop`` frames. The DC bin
       (the frame's mean: speed and current levels, gravity on the accelerometer) is kept.
    3. BatchNorm over the channels (learnt per-sensor scale), then ``blocks`` of
       Conv 3x3 → BN → ReLU with ``filters`` maps (the frequency axis is halved after each block
       but the first), flattened, Linear → BN to the shared dimension ``d``.
    """

    def __init__(
        self,
        imu_dims: int = 8,
        window: int = 60,
        frame: int = 40,
        hop: int = 20,
        filters: int = 32,
        blocks: int = 2,
        shared_dim: int = 256,
    ) -> None:
        super().__init__()
        n_freq, n_frames = spectral_shape(window, frame, hop)
        if blocks < 1:
            raise ValueError(f"spectral blocks must be at least 1, got {blocks}")
        self.imu_dims = imu_dims
        self.window = window
        self.frame = frame
        self.hop = hop
        n = torch.arange(frame, dtype=torch.float64)
        k = torch.arange(n_freq, dtype=torch.float64)
        hamming = 0.54 - 0.46 * torch.cos(2 * math.pi * n / (frame - 1))
        angle = 2 * math.pi * n[:, None] * k[None, :] / frame  # (frame, F)
        # one-sided amplitude spectrum: bins other than DC (and Nyquist) count twice
        scale = torch.full((n_freq,), 2.0, dtype=torch.float64) / hamming.sum()
        scale[0] = 1.0 / hamming.sum()
        if frame % 2 == 0:
            scale[-1] = 1.0 / hamming.sum()
        self.register_buffer("dft_re", (hamming[:, None] * torch.cos(angle) * scale).float())
        self.register_buffer("dft_im", (hamming[:, None] * torch.sin(angle) * scale).float())
        self.input_bn = nn.BatchNorm2d(imu_dims)
        layers: list[nn.Module] = []
        ch = imu_dims
        f = n_freq
        for b in range(blocks):
            layers += [nn.Conv2d(ch, filters, 3, padding=1), nn.BatchNorm2d(filters), nn.ReLU()]
            if b > 0 and f >= 2:
                layers.append(nn.MaxPool2d((2, 1)))
                f //= 2
            ch = filters
        self.conv = nn.Sequential(*layers)
        self.out = nn.Sequential(
            nn.Linear(filters * f * n_frames, shared_dim), nn.BatchNorm1d(shared_dim)
        )

    def spectrum(self, imu: torch.Tensor) -> torch.Tensor:
        """(B, D, C) → log1p amplitude spectra (B, C, F, T)."""
        frames = imu.transpose(1, 2).unfold(2, self.frame, self.hop)  # (B, C, T, frame)
        re = torch.matmul(frames, self.dft_re)  # (B, C, T, F)
        im = torch.matmul(frames, self.dft_im)
        mag = torch.sqrt(re * re + im * im + 1e-12)
        return torch.log1p(mag).transpose(2, 3)  # (B, C, F, T)

    def forward(self, imu: torch.Tensor) -> torch.Tensor:
        """(B, D, C) normalised IMU (+ actuation) window → F_imu (B, d)."""
        x = self.conv(self.input_bn(self.spectrum(imu)))
        return self.out(torch.flatten(x, 1))
