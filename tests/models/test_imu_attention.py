"""IMU self-attention (eq. 2) and denoising (eq. 3)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.imu_attention import IMUAttention


def test_attention_map_normalised_over_keys():
    torch.manual_seed(0)
    att = IMUAttention(in_dims=8, attn_dim=16, window=60, keep=50)
    a = att.attention_map(torch.randn(3, 60, 8))
    assert a.shape == (3, 60, 60)
    # eq. (2): softmax over the key axis i, per query step j
    torch.testing.assert_close(a.sum(dim=1), torch.ones(3, 60))


def test_denoising_keeps_most_self_attended_steps_in_time_order():
    torch.manual_seed(1)
    att = IMUAttention(in_dims=6, attn_dim=8, window=60, keep=50).eval()
    h = torch.randn(4, 60, 6)
    out = att(h)
    assert out.shape == (4, 50, 8)
    with torch.no_grad():
        a = att.attention_map(h)
        f_attn = torch.bmm(a.transpose(1, 2), att.value(h)).numpy()
        diag = torch.diagonal(a, dim1=1, dim2=2).numpy()
    for b in range(4):
        # eq. (3) as written: argsort(-A_map[i][i])[0 : f_s·D], then back into time order
        kept = np.sort(np.argsort(-diag[b], kind="stable")[:50])
        np.testing.assert_allclose(out[b].detach().numpy(), f_attn[b][kept], rtol=1e-5, atol=1e-6)
        dropped = np.setdiff1d(np.arange(60), kept)
        assert diag[b][dropped].max() <= diag[b][kept].min()


def test_plain_attention_when_denoising_off():
    att = IMUAttention(in_dims=8, attn_dim=8, window=60, keep=60)
    assert att(torch.randn(2, 60, 8)).shape == (2, 60, 8)


def test_kept_steps_follow_fs_times_d():
    assert VINetConfig().kept_steps == 50  # floor(5/6 · 60)
    assert VINetConfig(window=30).kept_steps == 25
    assert VINetConfig(denoise=False).kept_steps == 60


def test_keep_out_of_range_rejected():
    with pytest.raises(ValueError, match="keep"):
        IMUAttention(in_dims=6, attn_dim=8, window=10, keep=11)
