"""Self-attention over the IMU window (eq. 2) and attention-based IMU denoising (eq. 3)."""

from __future__ import annotations

import math

import torch
from torch import nn

__all__ = ["IMUAttention"]


class IMUAttention(nn.Module):
    """H (B, D, C) → F_d (B, k, e): eq. (2), then eq. (3) when ``keep < D``.

    eq. (2) writes ``F_attn = softmax(k(H)^T · q(H))^T · v(H)`` with features as columns, so
    ``A_map[i][j] = softmax_i(k_i · q_j)`` is D × D, normalised over the key step i for each
    query step j, and ``F_attn[j] = sum_i A_map[i][j] v_i``: ordinary self-attention. We scale the
    logits by 1/sqrt(e) as in "Attention is all you need" (the paper cites it; the scale keeps the
    softmax from saturating on normalised IMU data and leaves the ranking of eq. (3) intact).

    eq. (3) keeps the ``keep = floor(f_s · D)`` steps with the largest self-attention
    ``A_map[i][i]``. Choice: the kept steps stay in **time order** (the argsort's indices are sorted
    again), because the layers after the attention flatten the steps and are position-sensitive;
    in argsort order, a row of the flattened feature would mean "the n-th most attended step",
    which changes from window to window. ``keep == D`` is the plain attention module (ablation
    "IMU denoising" off).
    """

    def __init__(self, in_dims: int, attn_dim: int, window: int, keep: int) -> None:
        super().__init__()
        if not 1 <= keep <= window:
            raise ValueError(f"keep must be in [1, {window}], got {keep}")
        self.key = nn.Linear(in_dims, attn_dim)
        self.query = nn.Linear(in_dims, attn_dim)
        self.value = nn.Linear(in_dims, attn_dim)
        self.window = window
        self.keep = keep
        self.scale = 1.0 / math.sqrt(attn_dim)

    def attention_map(self, h: torch.Tensor) -> torch.Tensor:
        """A_map (B, D, D) with ``A_map[b, i, j]`` = weight of key step i for query step j."""
        k = self.key(h)  # (B, D, e)
        q = self.query(h)  # (B, D, e)
        logits = torch.bmm(k, q.transpose(1, 2)) * self.scale  # (B, D_i, D_j)
        return torch.softmax(logits, dim=1)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        """(B, D, C) → (B, keep, e)."""
        a_map = self.attention_map(h)  # (B, D, D)
        f_attn = torch.bmm(a_map.transpose(1, 2), self.value(h))  # eq. (2): (B, D, e)
        if self.keep == self.window:
            return f_attn
        # eq. (3): the keep most self-attended steps, back in time order
        diag = torch.diagonal(a_map, dim1=1, dim2=2)  # (B, D)
        idx = torch.topk(diag, self.keep, dim=1).indices
        idx = torch.sort(idx, dim=1).values  # (B, keep)
        idx = idx.unsqueeze(-1).expand(-1, -1, f_attn.shape[-1])
        return torch.gather(f_attn, 1, idx)
