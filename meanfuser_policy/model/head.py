"""The MeanFlow head: the mean velocity ``u(z, r, t | scene)`` of every proposal, in one decoder layer.

As in MeanFuser's public code (DESIGN.md section 5):

1. each noisy plan ``(8, 4)`` is flattened to 32 values and projected to one query token, plus a learned
   position;
2. the memory is ``[time token; BEV tokens; context tokens]`` plus a learned memory position, where the
   time token is ``sinusoid(t) + sinusoid(t - r)`` of the raw times in [0, 1] (no MLP);
3. ONE post-norm decoder layer (d_model 128, 8 heads, FFN 1024, dropout 0); the proposals do not attend
   to each other;
4. LayerNorm -> Linear(128 -> 32) -> ``(8, 4)``. Weights N(0, 0.02), biases zero.

Unlike the official code, the K proposals of a scene are K query tokens against one memory (see
:class:`~meanfuser_policy.model.attention.DecoderLayer`), the same math with the memory projected once.
"""

from __future__ import annotations

import math

import torch
from einops import rearrange
from torch import Tensor, nn

from meanfuser_policy.model.attention import DecoderLayer, init_weights
from meanfuser_policy.model.codec import LATENT_DIM, PLAN_STEPS


def sinusoid(x: Tensor, dim: int, max_period: float = 10000.0) -> Tensor:
    """Sinusoidal embedding ``(B, dim)`` of scalars ``x (B,)``."""
    half = dim // 2
    freqs = torch.exp(-math.log(max_period) * torch.arange(half, device=x.device, dtype=x.dtype) / half)
    angles = x[:, None] * freqs[None]
    return torch.cat([torch.cos(angles), torch.sin(angles)], dim=-1)


class MeanFlowHead(nn.Module):
    """``forward(z (B, K, 8, 4), r (B,), t (B,), scene_tokens (B, M, D)) -> u (B, K, 8, 4)``."""

    def __init__(self, d_model: int, num_heads: int, ffn_dim: int, num_scene_tokens: int) -> None:
        super().__init__()
        self.d_model = d_model
        self.query_proj = nn.Linear(PLAN_STEPS * LATENT_DIM, d_model)
        self.query_pos = nn.Parameter(torch.zeros(1, 1, d_model))
        self.memory_pos = nn.Parameter(torch.zeros(1, 1 + num_scene_tokens, d_model))
        self.layer = DecoderLayer(d_model, num_heads, ffn_dim, independent_queries=True)
        self.out = nn.Sequential(nn.LayerNorm(d_model), nn.Linear(d_model, PLAN_STEPS * LATENT_DIM))
        init_weights(self)
        nn.init.normal_(self.query_pos, std=0.02)
        nn.init.normal_(self.memory_pos, std=0.02)

    def forward(self, z: Tensor, r: Tensor, t: Tensor, scene_tokens: Tensor) -> Tensor:
        time_token = sinusoid(t, self.d_model) + sinusoid(t - r, self.d_model)
        memory = torch.cat([time_token[:, None], scene_tokens], dim=1) + self.memory_pos
        query = self.query_proj(rearrange(z, "b k s c -> b k (s c)")) + self.query_pos
        x, _ = self.layer(query, memory)
        return rearrange(self.out(x), "b k (s c) -> b k s c", s=PLAN_STEPS)
