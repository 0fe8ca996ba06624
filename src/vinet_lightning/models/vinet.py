"""VINet: image branch + IMU branch → fusion → FC head, with intermediate heads on each branch."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.fusion import ConcatFusion, LearnedWeightFusion
from vinet_lightning.models.image_branch import ImageBranch
from vinet_lightning.models.imu_branch import IMUBranch
from vinet_lightning.models.imu_spectral import SpectralIMUEncoder

__all__ = ["VINet", "build_vinet"]


def _head(in_dim: int, hidden: int, num_classes: int, dropout: float) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(in_dim, hidden),
        nn.ReLU(inplace=True),
        nn.Dropout(dropout),
        nn.Linear(hidden, num_classes),
    )


class VINet(nn.Module):
    """The whole network (paper Fig. 2) for one :class:`VINetConfig`.

    ``forward(image, imu)`` returns class scores (B, n) and is what TorchScript deploys; both
    inputs are always taken (an image-only or IMU-only model ignores the other), so every
    deployed model has one signature. ``forward_all`` also returns the branch features F_img,
    F_imu and the intermediate heads' scores that the losses need (eq. 5 on each branch, eq. 6).
    The single-modality baselines are a branch plus the same FC head, "directly separated" from
    VINet as in the paper's comparison tables.
    """

    def __init__(self, config: VINetConfig) -> None:
        super().__init__()
        self.config = config
        self.modality_dropout = float(config.modality_dropout)
        c = config
        self.image_branch: ImageBranch | None = None
        self.imu_branch: IMUBranch | SpectralIMUEncoder | None = None
        self.fusion: nn.Module | None = None
        self.image_head: nn.Module | None = None
        self.imu_head: nn.Module | None = None
        if c.uses_image:
            self.image_branch = ImageBranch(
                c.backbone, c.pretrained, c.patch_size, c.shared_dim, c.dropout
            )
        if c.uses_imu and c.imu_encoder == "spectral":
            self.imu_branch = SpectralIMUEncoder(
                c.imu_dims,
                c.window,
                c.spectral_frame,
                c.spectral_hop,
                c.spectral_filters,
                c.spectral_blocks,
                c.shared_dim,
            )
        elif c.uses_imu:
            self.imu_branch = IMUBranch(
                c.imu_dims, c.window, c.kept_steps, c.attn_dim, c.imu_hidden, c.shared_dim
            )
        if c.modality == "both":
            fusion = LearnedWeightFusion if c.learned_weighting else ConcatFusion
            self.fusion = fusion(c.shared_dim)
            head_in = self.fusion.out_dim
            # intermediate heads: the inter CE of each branch (eq. 5 "on each branch")
            self.image_head = nn.Linear(c.shared_dim, c.num_classes)
            self.imu_head = nn.Linear(c.shared_dim, c.num_classes)
        else:
            head_in = c.shared_dim
        self.head = _head(head_in, c.head_hidden, c.num_classes, c.dropout)

    def forward_all(self, image: torch.Tensor, imu: torch.Tensor) -> dict[str, torch.Tensor]:
        """Scores and features: ``logits`` always; ``f_img``/``f_imu`` per branch present;
        ``logits_img``/``logits_imu`` (intermediate heads) when both branches are present."""
        out: dict[str, torch.Tensor] = {}
        f_img = torch.empty(0)
        f_imu = torch.empty(0)
        if self.image_branch is not None:
            f_img = self.image_branch(image)
            out["f_img"] = f_img
        if self.imu_branch is not None:
            f_imu = self.imu_branch(imu)
            out["f_imu"] = f_imu
        if self.fusion is not None:
            if self.training and self.modality_dropout > 0:
                f_img, f_imu = self._drop_modality(f_img, f_imu)
            fused = self.fusion(f_img, f_imu)
        elif self.image_branch is not None:
            fused = f_img
        else:
            fused = f_imu
        out["logits"] = self.head(fused)
        if self.image_head is not None:
            out["logits_img"] = self.image_head(f_img)
        if self.imu_head is not None:
            out["logits_imu"] = self.imu_head(f_imu)
        return out

    def _drop_modality(
        self, f_img: torch.Tensor, f_imu: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero F_img or F_imu of a random ``modality_dropout`` share of the samples (never both)."""
        n = f_img.shape[0]
        drop = torch.rand(n, device=f_img.device) < self.modality_dropout
        which = torch.rand(n, device=f_img.device) < 0.5  # True: drop the image
        keep_img = (~(drop & which)).to(f_img.dtype).unsqueeze(1)
        keep_imu = (~(drop & ~which)).to(f_imu.dtype).unsqueeze(1)
        return f_img * keep_img, f_imu * keep_imu

    def forward(self, image: torch.Tensor, imu: torch.Tensor) -> torch.Tensor:
        """(B, 3, l, l) RGB in [0, 1] and (B, D, C) normalised IMU (+PWM) → scores (B, n)."""
        return self.forward_all(image, imu)["logits"]


def build_vinet(**kwargs: Any) -> VINet:
    """A :class:`VINet` from keyword settings (the fields of :class:`VINetConfig`)."""
    return VINet(VINetConfig(**kwargs))
