"""Training-time augmentations on whole batches: image colour, blur, rotation; IMU noise, scale.

Applied only to the train split (the datamodule passes none for val/test); each is off when its
strength is 0. Work on torch tensors per batch so they cost little next to loading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
import torch.utils.data

__all__ = ["Augment"]


@dataclass
class Augment:
    """Random per-sample transforms of a batch dict (``image`` (B,3,P,P) in [0,1], ``imu``)."""

    brightness: float = 0.2  # multiply by 1 ± this
    contrast: float = 0.2
    saturation: float = 0.2
    blur_p: float = 0.2  # probability of a 3x3 Gaussian blur
    rotate_deg: float = 10.0  # uniform rotation in ± this (patch corners filled by reflection)
    imu_noise: float = 0.05  # Gaussian noise, in units of the normalised IMU
    imu_scale: float = 0.1  # multiply each sample's IMU by 1 ± this
    seed: int = 0

    def __post_init__(self) -> None:
        self._g = torch.Generator().manual_seed(self.seed)
        self._worker: int | None = None

    def _reseed_in_worker(self) -> None:
        # each DataLoader worker (and epoch) gets its own stream, not a copy of the parent's
        info = torch.utils.data.get_worker_info()
        if info is not None and self._worker != info.id:
            self._worker = info.id
            self._g.manual_seed(info.seed)

    def _u(self, b: int, amp: float) -> torch.Tensor:
        return 1 + (torch.rand(b, generator=self._g) * 2 - 1) * amp

    def __call__(self, batch: dict) -> dict:
        """Return the batch with augmented ``image`` and ``imu`` (new tensors)."""
        self._reseed_in_worker()
        img, imu = batch["image"], batch["imu"]
        b = imu.shape[0]
        if img.dim() == 4 and img.stride(0) != 0:
            img = img * self._u(b, self.brightness).view(b, 1, 1, 1)
            mean = img.mean(dim=(1, 2, 3), keepdim=True)
            img = (img - mean) * self._u(b, self.contrast).view(b, 1, 1, 1) + mean
            grey = img.mean(dim=1, keepdim=True)
            img = (img - grey) * self._u(b, self.saturation).view(b, 1, 1, 1) + grey
            if self.blur_p > 0:
                k = torch.tensor([1.0, 2.0, 1.0])
                k = (k[:, None] * k[None, :] / 16).expand(3, 1, 3, 3)
                blurred = F.conv2d(F.pad(img, (1, 1, 1, 1), mode="replicate"), k, groups=3)
                m = (torch.rand(b, generator=self._g) < self.blur_p).view(b, 1, 1, 1)
                img = torch.where(m, blurred, img)
            if self.rotate_deg > 0:
                a = (torch.rand(b, generator=self._g) * 2 - 1) * math.radians(self.rotate_deg)
                c, s = torch.cos(a), torch.sin(a)
                theta = torch.stack(
                    [
                        torch.stack([c, -s, torch.zeros(b)], 1),
                        torch.stack([s, c, torch.zeros(b)], 1),
                    ],
                    1,
                )
                grid = F.affine_grid(theta, list(img.shape), align_corners=False)
                img = F.grid_sample(img, grid, padding_mode="reflection", align_corners=False)
            img = img.clamp_(0, 1)
        imu = imu * self._u(b, self.imu_scale).view(b, 1, 1)
        if self.imu_noise > 0:
            imu = imu + torch.randn(imu.shape, generator=self._g) * self.imu_noise
        return {**batch, "image": img, "imu": imu}
