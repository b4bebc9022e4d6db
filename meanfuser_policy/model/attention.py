"""Plain multi-head attention and a post-norm transformer decoder layer.

Written out with matmul and softmax instead of ``nn.MultiheadAttention`` because forward-mode AD
(``torch.func.jvp`` in the MeanFlow loss) has no rule for the fused SDPA kernels (DESIGN.md section 5).
Shapes: queries ``(B, Q, D)``, memory ``(B, M, D)``.
"""

from __future__ import annotations

import math

import torch
from einops import rearrange
from torch import Tensor, nn


class Attention(nn.Module):
    """Multi-head scaled dot-product attention; returns the output and the head-averaged weights ``(B, Q, M)``."""

    def __init__(self, d_model: int, num_heads: int) -> None:
        super().__init__()
        if d_model % num_heads:
            raise ValueError(f"num_heads: d_model = {d_model} must be divisible by num_heads = {num_heads}")
        self.num_heads = num_heads
        self.q, self.k, self.v, self.out = (nn.Linear(d_model, d_model) for _ in range(4))

    def forward(self, query: Tensor, memory: Tensor) -> tuple[Tensor, Tensor]:
        h = self.num_heads
        q = rearrange(self.q(query), "b q (h d) -> b h q d", h=h)
        k = rearrange(self.k(memory), "b m (h d) -> b h m d", h=h)
        v = rearrange(self.v(memory), "b m (h d) -> b h m d", h=h)
        weights = torch.softmax(q @ k.transpose(-1, -2) / math.sqrt(q.shape[-1]), dim=-1)
        out = rearrange(weights @ v, "b h q d -> b q (h d)")
        return self.out(out), weights.mean(1)


class DecoderLayer(nn.Module):
    """Post-norm decoder layer: self-attention, cross-attention to a memory, feed-forward (dropout 0).

    Args:
        independent_queries: the queries do not attend to each other. Self-attention over one token is
            the identity of the softmax, so each query's self-attention is ``out(value(x))``: the same math as
            folding every query into its own batch row (the official head), with the memory's keys and
            values projected once per scene instead of once per query.
    """

    def __init__(self, d_model: int, num_heads: int, ffn_dim: int, independent_queries: bool = False) -> None:
        super().__init__()
        self.independent_queries = independent_queries
        # Independent queries need only the value and output projections of their self-attention.
        self.self_attn = nn.Sequential(nn.Linear(d_model, d_model), nn.Linear(d_model, d_model)) if independent_queries else Attention(d_model, num_heads)
        self.cross_attn = Attention(d_model, num_heads)
        self.ffn = nn.Sequential(nn.Linear(d_model, ffn_dim), nn.ReLU(), nn.Linear(ffn_dim, d_model))
        self.norm1, self.norm2, self.norm3 = (nn.LayerNorm(d_model) for _ in range(3))

    def forward(self, x: Tensor, memory: Tensor) -> tuple[Tensor, Tensor]:
        """Returns the new queries and the self-attention weights ``(B, Q, Q)`` (identity if independent)."""
        if self.independent_queries:
            sa = self.self_attn(x)
            sa_weights = torch.eye(x.shape[1], device=x.device, dtype=x.dtype).expand(x.shape[0], -1, -1)
        else:
            sa, sa_weights = self.self_attn(x, x)
        x = self.norm1(x + sa)
        x = self.norm2(x + self.cross_attn(x, memory)[0])
        return self.norm3(x + self.ffn(x)), sa_weights


def init_weights(module: nn.Module, std: float = 0.02) -> None:
    """N(0, std) weights and zero biases for linear layers and embeddings (MeanFuser's init)."""
    for m in module.modules():
        if isinstance(m, nn.Linear):
            nn.init.normal_(m.weight, std=std)
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, nn.Embedding):
            nn.init.normal_(m.weight, std=std)
