"""The MeanFlow objective and samplers, for any mean-velocity model ``u(z, r, t)``.

Time convention (DESIGN.md section 3; stated here and nowhere else): ``t = 1`` is noise, ``t = 0`` is
data. ``z_t = (1 - t) x + t e`` and the instantaneous velocity is ``v = e - x``. The mean velocity over
``[r, t]`` is ``u(z_t, r, t) = (z_t - z_r) / (t - r)``, so one step from noise is ``x = e - u(e, 0, 1)``
and N steps are ``z <- z - (t_i - t_{i+1}) u(z, t_{i+1}, t_i)``.

Training (MeanFlow, Geng et al. 2025; MeanFuser's public code):

1. draw ``(r, t)``: two logit-normal samples (``time_mu``, ``time_sigma``), sorted so ``r <= t``; then
   ``r = t`` with probability ``prob_r_eq_t`` (MeanFuser 0.5; MeanFlow's paper 0.75);
2. ``du/dt`` along the tangent ``(v, 0, 1)`` of ``(z, r, t)`` by a Jacobian-vector product;
3. loss = L1 between ``u + (t - r) * stopgrad(du/dt)`` and ``v`` (the MeanFlow identity), or MeanFlow's
   adaptively weighted squared error ``stopgrad(w) * ||delta||^2`` with ``w = 1 / (||delta||^2 + c)^p``.

With ``r = t`` the target is ``v``: plain flow matching is the special case ``prob_r_eq_t = 1``.

JVP modes: ``"func"`` runs ``torch.func.jvp`` (forward mode) under ``no_grad`` for ``du/dt`` plus a
normal forward for ``u`` (equivalent: only ``stopgrad(du/dt)`` enters the loss); ``"autograd"`` is the
official ``torch.autograd.functional.jvp(create_graph=True)`` (double backward).
NOTE: forward-mode AD has no rule for the fused SDPA kernels; the networks here use plain attention.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

VelocityModel = Callable[[Tensor, Tensor, Tensor], Tensor]
"""``u(z (B, ...), r (B,), t (B,)) -> (B, ...)``; conditioning is closed over."""

JVP_MODES = ("func", "autograd")
LOSS_TYPES = ("l1", "adaptive_l2")


@dataclass
class MeanFlowConfig:
    time_mu: float = -0.4
    """Mean of the logit-normal time distribution (MeanFuser's public code)."""
    time_sigma: float = 1.0
    """Std of the logit-normal time distribution."""
    prob_r_eq_t: float = 0.5
    """Probability that a sample has r = t (flow-matching target); MeanFuser 0.5, MeanFlow paper 0.75."""
    jvp_mode: str = "func"
    """``"func"``: torch.func.jvp under no_grad + a plain forward; ``"autograd"``: the official path."""
    loss_type: str = "l1"
    """``"l1"`` (MeanFuser) or ``"adaptive_l2"`` (MeanFlow's adaptive weighting)."""
    adaptive_power: float = 1.0
    """p of the adaptive weight 1 / (||delta||^2 + c)^p (MeanFlow: 1.0)."""
    adaptive_eps: float = 1e-3
    """c of the adaptive weight."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.prob_r_eq_t <= 1.0:
            raise ValueError(f"prob_r_eq_t: expected a probability in [0, 1], got {self.prob_r_eq_t}")
        if self.time_sigma <= 0:
            raise ValueError(f"time_sigma: expected > 0, got {self.time_sigma}")
        if self.jvp_mode not in JVP_MODES:
            raise ValueError(f"jvp_mode: expected one of {JVP_MODES}, got {self.jvp_mode!r}")
        if self.loss_type not in LOSS_TYPES:
            raise ValueError(f"loss_type: expected one of {LOSS_TYPES}, got {self.loss_type!r}")


def _expand(x: Tensor, like: Tensor) -> Tensor:
    return x.reshape(-1, *([1] * (like.ndim - 1)))


class MeanFlow:
    """Times, loss and samplers of MeanFlow; see the module docstring."""

    def __init__(self, config: MeanFlowConfig | None = None) -> None:
        self.config = config or MeanFlowConfig()

    def sample_times(self, batch_size: int, device=None, generator: torch.Generator | None = None) -> tuple[Tensor, Tensor]:
        """``(r, t)``, each ``(B,)``, with ``0 < r <= t < 1``."""
        c = self.config
        draws = torch.sigmoid(c.time_mu + c.time_sigma * torch.randn(2, batch_size, generator=generator, device=device))
        r, t = draws.min(0).values, draws.max(0).values
        same = torch.rand(batch_size, generator=generator, device=device) < c.prob_r_eq_t
        return torch.where(same, t, r), t

    def loss(self, u: VelocityModel, x: Tensor, e: Tensor, r: Tensor, t: Tensor) -> tuple[Tensor, Tensor]:
        """Loss (scalar) and the predicted mean velocity ``(B, ...)`` for data ``x`` and noise ``e``."""
        tt, rr = _expand(t, x), _expand(r, x)
        z = (1 - tt) * x + tt * e
        v = e - x
        tangents = (v, torch.zeros_like(r), torch.ones_like(t))
        if torch.equal(r, t):  # (t - r) du/dt vanishes: plain flow matching, no JVP to pay for
            pred = u(z, r, t)
            dudt = torch.zeros_like(pred)
        elif self.config.jvp_mode == "func":
            with torch.no_grad():
                _, dudt = torch.func.jvp(u, (z, r, t), tangents)
            pred = u(z, r, t)
        else:
            pred, dudt = torch.autograd.functional.jvp(u, (z, r, t), tangents, create_graph=True)
        delta = pred + (tt - rr) * dudt.detach() - v
        if self.config.loss_type == "l1":
            return delta.abs().mean(), pred
        sq = delta.pow(2).flatten(1).sum(1)
        w = 1.0 / (sq.detach() + self.config.adaptive_eps) ** self.config.adaptive_power
        return (w * sq).mean(), pred

    @staticmethod
    def sample(u: VelocityModel, e: Tensor, steps: int = 1, mean_velocity: bool = True) -> Tensor:
        """Data from noise ``e (B, ...)`` in ``steps`` steps.

        Args:
            mean_velocity: query ``u(z, t_{i+1}, t_i)`` (MeanFlow); False queries ``u(z, t_i, t_i)``,
                the Euler sampler of plain flow matching.
        """
        if steps < 1:
            raise ValueError(f"steps: expected >= 1, got {steps}")
        times = torch.linspace(1.0, 0.0, steps + 1, device=e.device, dtype=e.dtype)
        z = e
        for i in range(steps):
            t = times[i].expand(e.shape[0])
            r = times[i + 1].expand(e.shape[0]) if mean_velocity else t
            z = z - (times[i] - times[i + 1]) * u(z, r, t)
        return z
