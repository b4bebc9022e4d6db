"""From K proposals to the final plan: the ARM and the alternatives the ablations compare it with.

All selectors take the proposals in the codec's latent space ``(B, K, 8, 4)`` (detached: the selector's
loss does not train the head) and the context tokens ``(B, C, D)``, and return the final latent plan
``(B, 8, 4)`` plus per-proposal weights ``(B, K)`` for inspection.

- :class:`AdaptiveReconstruction` (ARM, MeanFuser paper section 3.3; public code): per-proposal MLP
  32 -> 256 -> 128, 3 post-norm decoder layers over the K proposal tokens (self-attention among the
  proposals, cross-attention to the context tokens, not the BEV grid), flatten K x 128 -> MLP
  1024 -> 128 -> 128 -> 32 (SiLU) -> the reconstructed plan. Trained with L1 to the ground truth. It can
  select one proposal or build a new plan; the proposal order (GMN component order) is meaningful.
  Weights: how much attention each proposal receives in the last layer.
- :class:`ClassifierSelector` (M0/M1): scores each proposal, trained with cross-entropy towards the
  proposal nearest to the ground truth; returns the argmax proposal. Weights: the softmax scores.
- :class:`AveragingSelector` (M3): the mean of the proposals; nothing to train.
- :class:`ResidualReconstruction` (not in the paper or its code): the ARM's trunk, but the plan is the
  score-weighted proposals plus a reconstructed offset, the scores trained like the classifier's. Why:
  the faithful ARM learns to plan from the context alone and ignores its proposals
  (``reports/benchmark/discussion.md``); starting from the proposals (the offset starts at zero) makes
  reading them the default path.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from einops import rearrange
from torch import Tensor, nn

from meanfuser_policy.model.attention import DecoderLayer, init_weights
from meanfuser_policy.model.codec import LATENT_DIM, PLAN_STEPS

FLAT = PLAN_STEPS * LATENT_DIM


def _proposal_mlp(d_model: int) -> nn.Module:
    return nn.Sequential(nn.Linear(FLAT, 256), nn.SiLU(), nn.Linear(256, d_model))


class AdaptiveReconstruction(nn.Module):
    def __init__(
        self, num_proposals: int, d_model: int, num_heads: int, ffn_dim: int, num_layers: int = 3, hidden_dim: int = 1024
    ) -> None:
        super().__init__()
        self.embed = _proposal_mlp(d_model)
        self.layers = nn.ModuleList(DecoderLayer(d_model, num_heads, ffn_dim) for _ in range(num_layers))
        self.reconstruct = nn.Sequential(
            nn.Linear(num_proposals * d_model, hidden_dim), nn.SiLU(), nn.Linear(hidden_dim, 128), nn.SiLU(),
            nn.Linear(128, 128), nn.SiLU(), nn.Linear(128, FLAT),
        )
        init_weights(self)

    def tokens(self, proposals: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        """Proposal tokens ``(B, K, D)`` after the decoder layers and the last layer's attention weights."""
        x = self.embed(rearrange(proposals, "b k s c -> b k (s c)"))
        for layer in self.layers:
            x, weights = layer(x, context)
        return x, weights

    def reconstructed(self, x: Tensor) -> Tensor:
        """The reconstruction MLP over the K flattened tokens, as a latent plan ``(B, 8, 4)``."""
        return rearrange(self.reconstruct(rearrange(x, "b k d -> b (k d)")), "b (s c) -> b s c", s=PLAN_STEPS)

    def forward(self, proposals: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        x, weights = self.tokens(proposals, context)
        return self.reconstructed(x), weights.mean(1)

    def loss(self, plan: Tensor, weights: Tensor, proposals: Tensor, target: Tensor) -> Tensor:
        return F.l1_loss(plan, target)


def _nearest_proposal(proposals: Tensor, target: Tensor) -> Tensor:
    """Index ``(B,)`` of the proposal closest to the target plan (mean L1 in the latent space)."""
    return (proposals - target[:, None]).abs().flatten(2).mean(-1).argmin(-1)


class ClassifierSelector(nn.Module):
    def __init__(self, num_proposals: int, d_model: int, num_heads: int, ffn_dim: int) -> None:
        super().__init__()
        self.embed = _proposal_mlp(d_model)
        self.layer = DecoderLayer(d_model, num_heads, ffn_dim, independent_queries=True)
        self.score = nn.Linear(d_model, 1)
        init_weights(self)

    def forward(self, proposals: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        x, _ = self.layer(self.embed(rearrange(proposals, "b k s c -> b k (s c)")), context)
        logits = self.score(x).squeeze(-1)
        best = logits.argmax(-1)
        return proposals[torch.arange(len(best), device=best.device), best], logits.softmax(-1)

    def loss(self, plan: Tensor, weights: Tensor, proposals: Tensor, target: Tensor) -> Tensor:
        return F.nll_loss(weights.clamp_min(1e-8).log(), _nearest_proposal(proposals, target))


class AveragingSelector(nn.Module):
    def forward(self, proposals: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        k = proposals.shape[1]
        return proposals.mean(1), torch.full(proposals.shape[:2], 1.0 / k, device=proposals.device)

    def loss(self, plan: Tensor, weights: Tensor, proposals: Tensor, target: Tensor) -> Tensor:
        return plan.new_zeros(())


class ResidualReconstruction(AdaptiveReconstruction):
    """The ARM's layers with a plan anchored on the proposals: ``sum_k w_k proposal_k + offset``.

    ``w = softmax(score(token_k))`` after the decoder layers; the offset is the ARM's reconstruction MLP,
    its last layer zero-initialised, so training starts from the weighted proposals. Loss: L1 of the
    plan to the ground truth plus the classifier's cross-entropy towards the nearest proposal (with the
    L1 alone the offset would be free to plan from the context alone, as the faithful ARM learned to).
    Weights: ``w``.
    """

    def __init__(
        self, num_proposals: int, d_model: int, num_heads: int, ffn_dim: int, num_layers: int = 3, hidden_dim: int = 1024
    ) -> None:
        super().__init__(num_proposals, d_model, num_heads, ffn_dim, num_layers, hidden_dim)
        self.score = nn.Linear(d_model, 1)
        init_weights(self.score)
        nn.init.zeros_(self.reconstruct[-1].weight)

    def forward(self, proposals: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        x, _ = self.tokens(proposals, context)
        weights = self.score(x).squeeze(-1).softmax(-1)
        return torch.einsum("bk,bksc->bsc", weights, proposals) + self.reconstructed(x), weights

    def loss(self, plan: Tensor, weights: Tensor, proposals: Tensor, target: Tensor) -> Tensor:
        return F.l1_loss(plan, target) + F.nll_loss(weights.clamp_min(1e-8).log(), _nearest_proposal(proposals, target))
