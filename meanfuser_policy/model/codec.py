"""Trajectory codec: ego-frame plans ``(..., 8, 3)`` <-> the generative head's space ``(..., 8, 4)``.

The official MeanFuser code (DESIGN.md section 3) models each plan as per-step displacements, normalised,
plus the heading as sine and cosine::

    z_k = [(dx_k - mean_dx) / range_dx, (dy_k - mean_dy) / range_dy, sin(heading_k), cos(heading_k)]

with ``dx_k = x_k - x_{k-1}`` and ``x_0 = 0`` (the ego at plan time). Decoding is a cumulative sum and
``atan2``. The official constants are NAVSIM's; here :meth:`TrajectoryCodec.fit` takes them from the
training plans (``range = max(max - mean, mean - min)``) and keeps them as buffers, so they travel in
every checkpoint.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

PLAN_STEPS = 8
POSE_DIM = 3
LATENT_DIM = 4


def check_plans(plans: Tensor, name: str = "plans") -> None:
    """Raise ``ValueError`` unless ``plans`` is ``(..., 8, 3)`` and finite."""
    if plans.ndim < 2 or tuple(plans.shape[-2:]) != (PLAN_STEPS, POSE_DIM):
        raise ValueError(f"{name}: expected shape (..., {PLAN_STEPS}, {POSE_DIM}), got {tuple(plans.shape)}")
    if not torch.isfinite(plans).all():
        raise ValueError(f"{name}: plans must be finite, found NaN or inf")


class TrajectoryCodec(nn.Module):
    """Normalised displacement + sin/cos heading codec; statistics are buffers fitted on training plans."""

    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("delta_mean", torch.zeros(2))
        self.register_buffer("delta_range", torch.ones(2))
        self.register_buffer("fitted", torch.tensor(False))

    @torch.no_grad()
    def fit(self, plans: Tensor) -> None:
        """Fit the displacement statistics on training plans ``(N, 8, 3)``."""
        check_plans(plans, "codec.fit plans")
        deltas = self.deltas(plans.float()).reshape(-1, 2)
        mean = deltas.mean(0)
        spread = torch.maximum(deltas.max(0).values - mean, mean - deltas.min(0).values)
        self.delta_mean.copy_(mean)
        self.delta_range.copy_(spread.clamp_min(1e-3))
        self.fitted.fill_(True)

    @staticmethod
    def deltas(plans: Tensor) -> Tensor:
        """Per-step displacements ``(..., 8, 2)``, the first from the ego's origin."""
        xy = plans[..., :2]
        return torch.diff(xy, dim=-2, prepend=torch.zeros_like(xy[..., :1, :]))

    def encode(self, plans: Tensor) -> Tensor:
        """Plans ``(..., 8, 3)`` -> latent trajectories ``(..., 8, 4)``."""
        d = (self.deltas(plans) - self.delta_mean) / self.delta_range
        return torch.cat([d, torch.sin(plans[..., 2:3]), torch.cos(plans[..., 2:3])], dim=-1)

    def decode(self, z: Tensor) -> Tensor:
        """Latent trajectories ``(..., 8, 4)`` -> plans ``(..., 8, 3)``."""
        xy = torch.cumsum(z[..., :2] * self.delta_range + self.delta_mean, dim=-2)
        return torch.cat([xy, torch.atan2(z[..., 2:3], z[..., 3:4])], dim=-1)
