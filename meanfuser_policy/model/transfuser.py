"""TransFuser-style regression baseline: the MeanFuser scene encoder with an MLP that regresses one plan.

NAVSIM's TransFuser agent (DESIGN.md section 6), on this package's encoder so that only the planning
head differs from MeanFuser:

1. the scene encoder (:class:`~meanfuser_policy.model.encoder.SceneEncoder`) gives the trajectory query
   (the first learned query's output, ``ego_token``);
2. an MLP ``d_model -> ffn -> ffn -> 8 x 3`` regresses the ego-frame poses, the heading through
   ``tanh * pi``. NAVSIM regresses x, y in raw metres; at highway speeds (up to 120 m in 4 s) a freshly
   initialised MLP needs thousands of steps just to reach that scale, so by default
   (``normalize_targets``) x, y are predicted in units of the training plans' per-pose mean and std,
   fitted when training starts (stored as buffers), and the loss stays in metres;
3. loss: ``trajectory_loss_weight`` (NAVSIM: 10) x L1 to the expert plan + ``map_loss_weight`` x the
   map head's cross-entropy.

One plan per scene and no proposals: the unimodal reference point of the module ablation.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from einops import rearrange
from torch import Tensor, nn

from meanfuser_policy.model.codec import PLAN_STEPS, POSE_DIM, check_plans
from meanfuser_policy.model.encoder import MapHead, SceneEncoder


class TransFuserModel(nn.Module):
    """``config`` is a :class:`~meanfuser_policy.policy.configuration_transfuser.TransFuserConfig`."""

    def __init__(self, config, image_shape: tuple[int, int, int], state_dim: int) -> None:
        super().__init__()
        c = self.config = config
        self.encoder = SceneEncoder(
            image_shape, state_dim, c.backbone, c.d_model, c.num_heads, c.encoder_ffn_dim, c.num_context_tokens, c.encoder_layers
        )
        self.trajectory_head = nn.Sequential(
            nn.Linear(c.d_model, c.head_ffn_dim), nn.ReLU(),
            nn.Linear(c.head_ffn_dim, c.head_ffn_dim), nn.ReLU(),
            nn.Linear(c.head_ffn_dim, PLAN_STEPS * POSE_DIM),
        )
        self.map_head = MapHead(c.d_model, c.num_semantic_classes)
        # x, y statistics of the training plans (identity = NAVSIM's raw metres until fitted).
        self.register_buffer("xy_mean", torch.zeros(PLAN_STEPS, 2))
        self.register_buffer("xy_std", torch.ones(PLAN_STEPS, 2))

    @torch.no_grad()
    def fit_on_plans(self, plans: Tensor) -> None:
        """Per-pose x, y mean and std of the training plans ``(N, 8, 3)`` (if ``normalize_targets``)."""
        check_plans(plans, "plans")
        if self.config.normalize_targets:
            self.xy_mean.copy_(plans[..., :2].mean(0))
            self.xy_std.copy_(plans[..., :2].std(0).clamp_min(1e-3))

    def encode_scene(self, image: Tensor, state: Tensor) -> dict[str, Tensor]:
        return self.encoder(image, state)

    def regress(self, enc: dict[str, Tensor]) -> Tensor:
        """The plan ``(B, 8, 3)`` from the scene encoding: the planning head."""
        raw = rearrange(self.trajectory_head(enc["ego_token"]), "b (s c) -> b s c", c=POSE_DIM)
        xy = self.xy_mean + self.xy_std * raw[..., :2]
        return torch.cat([xy, torch.tanh(raw[..., 2:]) * math.pi], dim=-1)

    def compute_loss(self, image: Tensor, state: Tensor, plans: Tensor, semantic: Tensor | None) -> tuple[Tensor, dict[str, float]]:
        """Total loss and its parts for ``plans (B, 8, 3)`` and ``semantic (B, H, W)`` class indices."""
        check_plans(plans, "action")
        enc = self.encode_scene(image, state)
        plan = self.regress(enc)
        loss_traj = F.l1_loss(plan, plans)
        total = self.config.trajectory_loss_weight * loss_traj
        parts = {"loss_trajectory": loss_traj.item()}
        total = self.map_head.add_loss(total, parts, enc["feature_map"], semantic, self.config.map_loss_weight)
        return total, parts

    @torch.no_grad()
    def plan_from_scene(self, enc: dict[str, Tensor]) -> dict[str, Tensor]:
        return {"action": self.regress(enc)}

    @torch.no_grad()
    def plan(self, image: Tensor, state: Tensor) -> dict[str, Tensor]:
        """``action (B, 8, 3)``."""
        return self.plan_from_scene(self.encode_scene(image, state))
