"""uint8 patches are converted inside the network (the training device, the exported model)."""

from __future__ import annotations

import torch

from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.vinet import VINet


def test_uint8_and_float_patches_give_the_same_scores():
    torch.manual_seed(0)
    cfg = VINetConfig(
        num_classes=3, backbone="test_efficientnet", patch_size=32, shared_dim=16, head_hidden=16
    )
    net = VINet(cfg).eval()
    u8 = torch.randint(0, 256, (4, 3, 32, 32), dtype=torch.uint8)
    imu = torch.randn(4, cfg.window, cfg.imu_dims)
    with torch.no_grad():
        a = net(u8, imu)
        b = net(u8.float() / 255.0, imu)
    assert a.shape == (4, 3) and torch.allclose(a, b, atol=1e-5)
    # and in TorchScript, which the robot bundle runs
    scripted = torch.jit.script(net)
    with torch.no_grad():
        assert torch.allclose(scripted(u8, imu), a, atol=1e-5)
