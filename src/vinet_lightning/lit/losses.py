"""VINet's training loss: CE on the head + inter CE per branch (eq. 5) + shared embedding (eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from vinet_lightning.errors import ConfigError

__all__ = ["LossConfig", "vinet_loss"]


@dataclass(frozen=True)
class LossConfig:
    """Which loss terms train VINet, and their weights (the ablation table's first two columns).

    Fields:
        inter_ce: cross-entropy on the intermediate head of each branch (eq. 5 "on each branch").
        shared_embedding: the MSE between F_img and F_imu of eq. (6).
        ce_weight: weight of the head's cross-entropy (eq. 5).
        inter_ce_weight: weight of each branch's cross-entropy.
        mse_weight: weight of eq. (6).
        label_smoothing: of every cross-entropy (0 = the paper's plain CE).
    """

    inter_ce: bool = True
    shared_embedding: bool = True
    ce_weight: float = 1.0
    inter_ce_weight: float = 1.0
    mse_weight: float = 1.0
    label_smoothing: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ce_weight", "inter_ce_weight", "mse_weight"):
            if getattr(self, name) < 0:
                raise ConfigError(f"loss.{name}: must be ≥ 0, got {getattr(self, name)}")
        if not 0.0 <= self.label_smoothing < 1.0:
            raise ConfigError(
                f"loss.label_smoothing: must be in [0, 1), got {self.label_smoothing}"
            )


def vinet_loss(
    out: dict[str, torch.Tensor], target: torch.Tensor, cfg: LossConfig
) -> dict[str, torch.Tensor]:
    """The weighted terms and their sum (``loss``) for the outputs of ``VINet.forward_all``.

    eq. (6) sums the squared differences over the d channels; we average them instead (a constant
    1/d folded into ``mse_weight``), so one weight suits d = 256 and d = 512 alike and the term
    does not swamp the cross-entropies (≈ 2 per channel for BN-normalised features at the start).
    Inter CE and MSE need both branches; a single-modality model trains on the head's CE only.
    """
    terms: dict[str, torch.Tensor] = {}
    ce = F.cross_entropy(out["logits"], target, label_smoothing=cfg.label_smoothing)
    terms["loss_ce"] = ce
    total = cfg.ce_weight * ce
    if cfg.inter_ce and "logits_img" in out and "logits_imu" in out:
        ce_img = F.cross_entropy(out["logits_img"], target, label_smoothing=cfg.label_smoothing)
        ce_imu = F.cross_entropy(out["logits_imu"], target, label_smoothing=cfg.label_smoothing)
        terms["loss_ce_img"] = ce_img
        terms["loss_ce_imu"] = ce_imu
        total = total + cfg.inter_ce_weight * (ce_img + ce_imu)
    if cfg.shared_embedding and "f_img" in out and "f_imu" in out:
        mse = F.mse_loss(out["f_img"], out["f_imu"])  # eq. (6), channel-averaged
        terms["loss_mse"] = mse
        total = total + cfg.mse_weight * mse
    terms["loss"] = total
    return terms
