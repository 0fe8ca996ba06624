"""VINet shapes per configuration, gradients, and TorchScript parity for every deployable config."""

from __future__ import annotations

import warnings

import pytest
import torch

from vinet_lightning.errors import ConfigError
from vinet_lightning.models import VINet, VINetConfig

TINY = {"backbone": "test_efficientnet", "patch_size": 32, "shared_dim": 16, "head_hidden": 8}

# every row of the comparison and ablation tables, in small
CONFIGS = {
    "vinet": {},
    "vinet_imu6": {"imu_dims": 6},
    "no_denoise": {"denoise": False},
    "concat": {"learned_weighting": False},
    "image_only": {"modality": "image"},
    "imu_only": {"modality": "imu"},
    "imu_only_plain": {"modality": "imu", "denoise": False, "imu_dims": 6},
    "mobilenet": {"backbone": "mobilenetv3_small_050", "patch_size": 64},
    "spectral": {"imu_encoder": "spectral", "spectral_frame": 12, "spectral_hop": 6},
    "modality_dropout": {"modality_dropout": 0.5},
}


def _inputs(cfg: VINetConfig, batch: int = 3):
    g = torch.Generator().manual_seed(0)
    image = torch.rand(batch, 3, cfg.patch_size, cfg.patch_size, generator=g)
    imu = torch.randn(batch, cfg.window, cfg.imu_dims, generator=g)
    return image, imu


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_forward_shapes_and_keys(name):
    torch.manual_seed(0)
    cfg = VINetConfig(**{**TINY, **CONFIGS[name]})
    net = VINet(cfg)
    out = net.forward_all(*_inputs(cfg))
    assert out["logits"].shape == (3, cfg.num_classes)
    assert ("f_img" in out) == cfg.uses_image
    assert ("f_imu" in out) == cfg.uses_imu
    both = cfg.modality == "both"
    assert ("logits_img" in out) == both and ("logits_imu" in out) == both
    for key in ("f_img", "f_imu"):
        if key in out:
            assert out[key].shape == (3, cfg.shared_dim)
    assert all(torch.isfinite(v).all() for v in out.values())
    sum(v.sum() for k, v in out.items() if k.startswith("logits")).backward()
    no_grad = [n for n, p in net.named_parameters() if p.requires_grad and p.grad is None]
    assert not no_grad, f"parameters without gradient (DDP would fail): {no_grad}"


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_torchscript_matches_eager(name):
    torch.manual_seed(0)
    cfg = VINetConfig(**{**TINY, **CONFIGS[name]})
    net = VINet(cfg).eval()
    image, imu = _inputs(cfg, batch=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        scripted = torch.jit.script(net)
    with torch.no_grad():
        torch.testing.assert_close(scripted(image, imu), net(image, imu), rtol=1e-5, atol=1e-5)
        # batch 1 works too (the runtime's case; BN in eval mode)
        assert scripted(image[:1], imu[:1]).shape == (1, cfg.num_classes)


def test_normalisation_is_inside_the_model():
    cfg = VINetConfig(**TINY, modality="image")
    net = VINet(cfg)
    buffers = dict(net.named_buffers())
    torch.testing.assert_close(
        buffers["image_branch.mean"].flatten(), torch.tensor([0.485, 0.456, 0.406])
    )


def test_learned_weighting_starts_equal_and_is_trainable():
    net = VINet(VINetConfig(**TINY))
    alpha = net.fusion.alpha
    assert alpha.requires_grad and torch.all(torch.sigmoid(alpha) == 0.5)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("imu_dims", 5, "imu_dims"),  # 6 IMU channels at least (7 = IMU + 1 actuation)
        ("modality", "audio", "modality"),
        ("sample_rate", 0.0, "sample_rate"),
        ("num_classes", 1, "num_classes"),
    ],
)
def test_bad_config_is_one_clear_error(field, value, match):
    with pytest.raises(ConfigError, match=match):
        VINetConfig(**{field: value})


def test_modality_dropout_zeroes_one_branch_in_training_only():
    torch.manual_seed(0)
    cfg = VINetConfig(backbone="mobilenetv3_small_050", modality_dropout=0.9, shared_dim=16)
    net = VINet(cfg)
    seen: list[tuple[torch.Tensor, torch.Tensor]] = []
    net.fusion.register_forward_hook(lambda m, args, out: seen.append(args))
    image = torch.rand(64, 3, 128, 128)
    imu = torch.randn(64, 60, 8)
    net.train()
    net.forward_all(image, imu)
    f_img, f_imu = seen[-1]
    img_off = (f_img == 0).all(1)
    imu_off = (f_imu == 0).all(1)
    assert not (img_off & imu_off).any()  # never both
    assert 0.6 < (img_off | imu_off).float().mean() <= 1.0  # ~90 % of samples lose one branch
    assert img_off.any() and imu_off.any()
    net.eval()
    net.forward_all(image, imu)
    f_img, f_imu = seen[-1]
    assert (f_img != 0).any(1).all() and (f_imu != 0).any(1).all()  # eval: both branches
    with pytest.raises(ConfigError, match="modality_dropout"):
        VINetConfig(modality_dropout=1.0)
