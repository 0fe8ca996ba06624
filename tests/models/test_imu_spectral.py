"""The spectral IMU encoder: its spectra are numpy's, it trains, it exports."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vinet_lightning.errors import ConfigError
from vinet_lightning.models import SpectralIMUEncoder, VINet, VINetConfig


def test_spectrum_matches_numpy_hamming_rfft():
    torch.manual_seed(0)
    enc = SpectralIMUEncoder(imu_dims=6, window=170, frame=40, hop=20, shared_dim=16)
    imu = torch.randn(3, 170, 6)
    spec = enc.spectrum(imu).numpy()  # (B, C, F, T)
    assert spec.shape == (3, 6, 21, 7)
    x = imu.numpy()
    win = np.hamming(40)
    for t in range(7):
        seg = x[:, t * 20 : t * 20 + 40, :] * win[None, :, None]  # (B, 40, C)
        amp = np.abs(np.fft.rfft(seg, axis=1)) / win.sum()
        amp[:, 1:-1] *= 2
        np.testing.assert_allclose(spec[:, :, :, t], np.log1p(amp).transpose(0, 2, 1), atol=1e-5)


def test_sine_peaks_at_its_frequency_bin():
    enc = SpectralIMUEncoder(imu_dims=6, window=100, frame=50, hop=25, shared_dim=8)
    t = torch.arange(100) / 100.0  # 100 Hz
    imu = torch.zeros(1, 100, 6)
    imu[0, :, 2] = torch.sin(2 * torch.pi * 10.0 * t)  # 10 Hz: bin 5 of a 0.5 s frame
    amp = torch.expm1(enc.spectrum(imu))[0, 2]  # (F, T)
    assert int(amp.mean(1).argmax()) == 5
    assert float(amp[5].mean()) == pytest.approx(1.0, rel=0.1)  # unit amplitude
    assert float(torch.expm1(enc.spectrum(imu))[0, 0].max()) < 1e-4  # silent channel


def test_vinet_imu_only_spectral_learns_frequency_classes():
    """Two classes that differ only in vibration frequency: the spectral branch separates them."""
    torch.manual_seed(0)
    cfg = VINetConfig(
        num_classes=2,
        modality="imu",
        imu_dims=6,
        window=60,
        imu_encoder="spectral",
        spectral_frame=20,
        spectral_hop=10,
        shared_dim=32,
        head_hidden=16,
    )
    net = VINet(cfg)
    n = 64
    y = torch.arange(n) % 2
    t = torch.arange(60) / 30.0
    freq = torch.where(y == 0, 3.0, 9.0)[:, None]
    phase = torch.rand(n, 1) * 6.28
    imu = torch.randn(n, 60, 6) * 0.3
    imu[:, :, 5] += torch.sin(2 * torch.pi * freq * t[None] + phase)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    for _ in range(60):
        opt.zero_grad()
        loss = torch.nn.functional.cross_entropy(net(torch.empty(0), imu), y)
        loss.backward()
        opt.step()
    net.eval()
    acc = (net(torch.empty(0), imu).argmax(1) == y).float().mean()
    assert acc > 0.95


def test_spectral_vinet_scripts_and_matches_eager():
    torch.manual_seed(0)
    cfg = VINetConfig(
        num_classes=5,
        modality="imu",
        imu_dims=10,
        window=170,
        imu_encoder="spectral",
        shared_dim=32,
    )
    net = VINet(cfg).eval()
    imu = torch.randn(2, 170, 10)
    scripted = torch.jit.script(net)
    torch.testing.assert_close(scripted(torch.empty(0), imu), net(torch.empty(0), imu))


def test_spectral_frame_longer_than_window_rejected():
    with pytest.raises(ConfigError, match="spectral_frame"):
        VINetConfig(modality="imu", window=30, imu_encoder="spectral", spectral_frame=40)
    with pytest.raises(ConfigError, match="imu_encoder"):
        VINetConfig(imu_encoder="fourier")


def test_spectral_imu_model_exports_to_every_deploy_format(tmp_path):
    """TorchScript, torch.export (.pt2) and ONNX of a raw-input spectral model agree with eager."""
    from vinet_lightning.deploy.export import (
        export_onnx,
        export_pt2,
        export_torchscript,
        max_abs_diff,
        onnx_available,
        run_onnx,
        run_pt2,
        run_torchscript,
    )
    from vinet_lightning.models.raw_input import RawInputVINet

    torch.manual_seed(0)
    cfg = VINetConfig(
        num_classes=5,
        modality="imu",
        imu_dims=10,
        window=170,
        patch_size=32,
        imu_encoder="spectral",
        spectral_filters=8,
        shared_dim=16,
    )
    model = RawInputVINet(VINet(cfg), [0.0] * 10, [2.0] * 10).eval()
    image = torch.zeros(3, 3, 32, 32, dtype=torch.uint8)
    imu = torch.randn(3, 170, 10)
    with torch.no_grad():
        ref = model(image, imu).numpy()
    img_np, imu_np = image.numpy(), imu.numpy()
    ts = run_torchscript(export_torchscript(model, tmp_path / "m.ts"), img_np, imu_np)
    pt2 = run_pt2(export_pt2(model, image, imu, tmp_path / "m.pt2"), img_np, imu_np)
    assert max_abs_diff(ts, ref) < 1e-5 and max_abs_diff(pt2, ref) < 1e-5
    if onnx_available():
        out = run_onnx(export_onnx(model, image, imu, tmp_path / "m.onnx"), img_np, imu_np)
        if out is not None:
            assert max_abs_diff(out, ref) < 1e-4
