"""Noise priors of the generative head: the Gaussian Mixture Noise (GMN) and a standard Gaussian.

GMN (MeanFuser, paper section 3.2; public code, DESIGN.md section 5):

1. k-means with ``K`` clusters on the absolute training plans flattened to 24-D (:func:`kmeans`);
2. component ``k`` has ONE 4-vector mean: the average, over the cluster's members and over the 8
   steps, of their codec encoding; its std is a fixed scalar (``std = 0.1``); the model uses the mean
   times ``mean_scale = 0.5``;
3. training noise for a target plan comes from the component whose absolute cluster centre is nearest
   (mean over the 8 steps of the xy L2 distance): ``e = mean_scale * mu_k + std * eps``;
4. inference draws one sample per component, in the components' fixed order, so proposal ``k``
   always comes from component ``k`` (the ARM relies on the order).

The official code recomputes the scaled mean at load time and leaves it out of the state dict; here
the whole prior (centres, means, std, scale) is buffers, so a checkpoint carries it.

The paper's "manual design" variant (``method="manual"``, :func:`manual_mode_plans`) replaces k-means by hand-made driving modes
(speeds times lateral offsets) with the same fixed std. :class:`StandardGaussianPrior` is the
ablation's N(0, I) with ``K`` independent proposals.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from meanfuser_policy.model.codec import LATENT_DIM, PLAN_STEPS, TrajectoryCodec, check_plans


def kmeans(points: Tensor, k: int, iterations: int = 50, seed: int = 0) -> tuple[Tensor, Tensor]:
    """Lloyd's k-means with k-means++ seeding on ``points (N, D)``; returns centres ``(k, D)`` and labels ``(N,)``."""
    if points.shape[0] < k:
        raise ValueError(f"kmeans: need at least k = {k} points, got {points.shape[0]}")
    g = torch.Generator().manual_seed(seed)
    points = points.double()
    centres = points[torch.randint(len(points), (1,), generator=g)]
    for _ in range(1, k):
        d2 = torch.cdist(points, centres).min(1).values ** 2
        centres = torch.cat([centres, points[torch.multinomial(d2 / d2.sum(), 1, generator=g)]])
    for _ in range(iterations):
        labels = torch.cdist(points, centres).argmin(1)
        new = torch.stack([points[labels == j].mean(0) if (labels == j).any() else centres[j] for j in range(k)])
        if torch.allclose(new, centres):
            break
        centres = new
    labels = torch.cdist(points, centres).argmin(1)
    return centres.float(), labels


class GaussianMixturePrior(nn.Module):
    """GMN: one Gaussian per driving mode; see the module docstring for the algorithm.

    Args:
        num_components: K, also the number of proposals at inference.
        std: the fixed per-component std (official 0.1).
        mean_scale: factor on the component means (official 0.5).
        method: ``"kmeans"`` (official) or ``"manual"`` (the paper's hand-made modes).
    """

    METHODS = ("kmeans", "manual")

    def __init__(self, num_components: int, std: float = 0.1, mean_scale: float = 0.5, method: str = "kmeans") -> None:
        super().__init__()
        if method not in self.METHODS:
            raise ValueError(f"GaussianMixturePrior method: expected one of {self.METHODS}, got {method!r}")
        self.num_components, self.method = num_components, method
        self.register_buffer("centres", torch.zeros(num_components, PLAN_STEPS, 3))
        self.register_buffer("means", torch.zeros(num_components, LATENT_DIM))
        self.register_buffer("std", torch.tensor(float(std)))
        self.register_buffer("mean_scale", torch.tensor(float(mean_scale)))
        self.register_buffer("fitted", torch.tensor(False))

    @torch.no_grad()
    def fit(self, plans: Tensor, codec: TrajectoryCodec, seed: int = 0) -> Tensor:
        """k-means on training plans ``(N, 8, 3)`` (codec already fitted); returns the labels ``(N,)``."""
        check_plans(plans, "GMN fit plans")
        if self.method == "manual":
            modes = manual_mode_plans(plans, self.num_components)
            self.set_components(modes, codec.encode(modes).mean(1))
            return self.component_of(plans)
        centres, labels = kmeans(plans.reshape(len(plans), -1), self.num_components, seed=seed)
        encoded = codec.encode(plans.float())
        centres = centres.reshape(-1, PLAN_STEPS, 3)
        # An empty cluster (duplicate points) keeps its centre's own encoding as its mean.
        means = torch.stack([
            encoded[labels == j].mean((0, 1)) if (labels == j).any() else codec.encode(centres[j]).mean(0)
            for j in range(self.num_components)
        ])
        self.set_components(centres, means)
        return labels

    @torch.no_grad()
    def set_components(self, centres: Tensor, means: Tensor) -> None:
        self.centres.copy_(centres)
        self.means.copy_(means)
        self.fitted.fill_(True)

    def component_of(self, plans: Tensor) -> Tensor:
        """Index ``(B,)`` of the component nearest to each plan ``(B, 8, 3)``."""
        d = torch.linalg.vector_norm(plans[:, None, :, :2] - self.centres[None, :, :, :2], dim=-1).mean(-1)
        return d.argmin(1)

    def component_means(self) -> Tensor:
        """The scaled means broadcast over the plan steps, ``(K, 8, 4)``."""
        return (self.mean_scale * self.means)[:, None, :].expand(-1, PLAN_STEPS, -1)

    def sample_for_targets(self, plans: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Training noise ``(B, 8, 4)``: from each target plan's nearest component."""
        mu = self.component_means()[self.component_of(plans)]
        return mu + self.std * torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)

    def sample_proposals(self, batch_size: int, generator: torch.Generator | None = None) -> Tensor:
        """Inference noise ``(B, K, 8, 4)``: one sample per component, in component order."""
        mu = self.component_means()[None].expand(batch_size, -1, -1, -1)
        return mu + self.std * torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)


class StandardGaussianPrior(nn.Module):
    """N(0, I) noise with ``num_proposals`` independent samples at inference (the ablation's M0)."""

    def __init__(self, num_proposals: int) -> None:
        super().__init__()
        self.num_components = num_proposals
        self.register_buffer("fitted", torch.tensor(True))

    def fit(self, plans: Tensor, codec: TrajectoryCodec, seed: int = 0) -> None:  # nothing to fit
        check_plans(plans, "prior fit plans")

    def sample_for_targets(self, plans: Tensor, generator: torch.Generator | None = None) -> Tensor:
        return torch.randn(plans.shape[0], PLAN_STEPS, LATENT_DIM, generator=generator, device=plans.device)

    def sample_proposals(self, batch_size: int, generator: torch.Generator | None = None) -> Tensor:
        return torch.randn(batch_size, self.num_components, PLAN_STEPS, LATENT_DIM, generator=generator, device=self.fitted.device)


def manual_mode_plans(plans: Tensor, k: int, lane_width: float = 4.0, horizon_s: float = 4.0) -> Tensor:
    """Hand-made driving modes ``(k, 8, 3)``: speeds spread over the training plans' quantiles times
    {keep lane, change left, change right}, the paper's "manual design" alternative to k-means."""
    check_plans(plans, "manual GMN plans")
    offsets = [0.0, lane_width, -lane_width]
    speed_levels = max(1, math.ceil(k / len(offsets)))
    distance = plans[:, -1, 0]
    quantiles = torch.linspace(0.1, 0.9, speed_levels) if speed_levels > 1 else torch.tensor([0.5])
    speeds = torch.quantile(distance.float(), quantiles) / horizon_s
    s = torch.linspace(1.0 / PLAN_STEPS, 1.0, PLAN_STEPS)
    modes = []
    for j in range(k):
        speed, offset = speeds[j // len(offsets)], offsets[j % len(offsets)]
        x = speed * horizon_s * s
        y = offset * (1 - torch.cos(math.pi * s)) / 2  # a smooth lane change over the horizon
        dy = offset * math.pi / 2 * torch.sin(math.pi * s) / (speed * horizon_s).clamp_min(1e-3)
        modes.append(torch.stack([x, y, torch.atan(dy)], dim=-1))
    return torch.stack(modes)

