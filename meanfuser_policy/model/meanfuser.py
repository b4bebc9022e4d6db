"""MeanFuser (CVPR 2026): GMN noise -> one MeanFlow step -> K proposals -> ARM -> the final plan.

The network behind both faces of the package (the LeRobot policy and the TensorDict module). Per scene:

1. the scene encoder turns the BEV image and the ego status into BEV tokens and context tokens;
2. the prior draws one noise sample per GMN component ``(K, 8, 4)``;
3. the MeanFlow head maps each to a proposal in ONE evaluation, ``x = e - u(e, r=0, t=1)`` (or N steps);
4. the selector (ARM by default) attends over the proposals and the context and reconstructs the plan;
5. the codec decodes proposals and plan to ego-frame poses ``(8, 3)``.

Training loss (public code): ``7.0 L_MeanFlow + 2.0 L_selector + 1.0 L_map`` (config weights), where the
selector is trained on detached one-step proposals sampled during training.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from meanfuser_policy.model.codec import PLAN_STEPS, TrajectoryCodec, check_plans
from meanfuser_policy.model.encoder import MapHead, SceneEncoder
from meanfuser_policy.model.head import MeanFlowHead
from meanfuser_policy.model.meanflow import MeanFlow
from meanfuser_policy.model.priors import GaussianMixturePrior, StandardGaussianPrior
from meanfuser_policy.model.selectors import AdaptiveReconstruction, AveragingSelector, ClassifierSelector, ResidualReconstruction


class MeanFuserModel(nn.Module):
    """The network; ``config`` is a :class:`~meanfuser_policy.policies.meanfuser.configuration_meanfuser.MeanFuserConfig`.

    Args:
        image_shape: ``(3, H, W)`` of the BEV image; state_dim: size of ``observation.state``.
    """

    def __init__(self, config, image_shape: tuple[int, int, int], state_dim: int) -> None:
        super().__init__()
        c = self.config = config
        self.encoder = SceneEncoder(
            image_shape, state_dim, c.backbone, c.d_model, c.num_heads, c.encoder_ffn_dim, c.num_context_tokens, c.encoder_layers
        )
        self.codec = TrajectoryCodec()
        if c.prior == "gmn":
            self.prior = GaussianMixturePrior(c.num_proposals, c.gmn_std, c.gmn_mean_scale, c.gmn_method)
        else:
            self.prior = StandardGaussianPrior(c.num_proposals)
        self.head = MeanFlowHead(c.d_model, c.num_heads, c.head_ffn_dim, self.encoder.num_bev_tokens + c.num_context_tokens)
        if c.selector == "arm":
            self.selector = AdaptiveReconstruction(c.num_proposals, c.d_model, c.num_heads, c.arm_ffn_dim, c.arm_layers, c.arm_hidden_dim)
        elif c.selector == "residual_arm":
            self.selector = ResidualReconstruction(c.num_proposals, c.d_model, c.num_heads, c.arm_ffn_dim, c.arm_layers, c.arm_hidden_dim)
        elif c.selector == "classifier":
            self.selector = ClassifierSelector(c.num_proposals, c.d_model, c.num_heads, c.arm_ffn_dim)
        else:
            self.selector = AveragingSelector()
        self.map_head = MapHead(c.d_model, c.num_semantic_classes)
        self.meanflow = MeanFlow(c.meanflow_config())

    @property
    def fitted(self) -> bool:
        return bool(self.codec.fitted) and bool(self.prior.fitted)

    @torch.no_grad()
    def fit_on_plans(self, plans: Tensor) -> Tensor | None:
        """Fit the codec statistics and the prior on the training plans ``(N, 8, 3)``; returns GMN labels."""
        self.codec.fit(plans)
        return self.prior.fit(plans, self.codec, seed=self.config.kmeans_seed)

    def _check_fitted(self) -> None:
        if not self.fitted:
            raise RuntimeError(
                "MeanFuser: the trajectory codec and the noise prior are not fitted; train from a dataset "
                "(they are fitted on its plans at the start) or load a trained checkpoint"
            )

    def velocity(self, scene_tokens: Tensor):
        """``u(z (B, K, 8, 4), r (B,), t (B,))`` for fixed scene tokens."""
        return lambda z, r, t: self.head(z, r, t, scene_tokens)

    def encode_scene(self, image: Tensor, state: Tensor) -> dict[str, Tensor]:
        enc = self.encoder(image, state)
        enc["scene_tokens"] = torch.cat([enc["bev_tokens"], enc["context"]], dim=1)
        return enc

    def sample_proposals(self, scene_tokens: Tensor, steps: int | None = None, generator=None) -> Tensor:
        """Latent proposals ``(B, K, 8, 4)`` from the prior in ``steps`` (default: config) head evaluations."""
        e = self.prior.sample_proposals(scene_tokens.shape[0], generator).to(scene_tokens.dtype)
        steps = steps or self.config.num_inference_steps
        return self.meanflow.sample(self.velocity(scene_tokens), e, steps, mean_velocity=self.config.sampler_mean_velocity)

    def compute_loss(self, image: Tensor, state: Tensor, plans: Tensor, semantic: Tensor | None) -> tuple[Tensor, dict[str, float]]:
        """Total loss and its parts for a batch: ``plans (B, 8, 3)``, ``semantic (B, H, W)`` class indices."""
        self._check_fitted()
        check_plans(plans, "action")
        c = self.config
        enc = self.encode_scene(image, state)
        x = self.codec.encode(plans)[:, None]  # one query per scene: (B, 1, 8, 4)
        e = self.prior.sample_for_targets(plans)[:, None].to(x.dtype)
        r, t = self.meanflow.sample_times(x.shape[0], device=x.device)
        loss_mf, _ = self.meanflow.loss(self.velocity(enc["scene_tokens"]), x, e, r, t)
        with torch.no_grad():
            proposals = self.sample_proposals(enc["scene_tokens"].detach(), steps=1)
        plan, weights = self.selector(proposals, enc["context"])
        loss_sel = self.selector.loss(plan, weights, proposals, x[:, 0])
        total = c.meanflow_loss_weight * loss_mf + c.selector_loss_weight * loss_sel
        parts = {"loss_meanflow": loss_mf.item(), "loss_selector": loss_sel.item()}
        total = self.map_head.add_loss(total, parts, enc["feature_map"], semantic, c.map_loss_weight)
        return total, parts

    @torch.no_grad()
    def plan_from_scene(self, enc: dict[str, Tensor], steps: int | None = None, generator=None) -> dict[str, Tensor]:
        """The planning head: prior sample, ``steps`` head evaluations, selector, plan decoding."""
        self._check_fitted()
        proposals = self.sample_proposals(enc["scene_tokens"], steps, generator)
        plan, weights = self.selector(proposals, enc["context"])
        return {"action": self.codec.decode(plan), "proposals": self.codec.decode(proposals), "weights": weights}

    @torch.no_grad()
    def plan(self, image: Tensor, state: Tensor, steps: int | None = None, generator=None) -> dict[str, Tensor]:
        """``action (B, 8, 3)``, ``proposals (B, K, 8, 3)`` and the selector's ``weights (B, K)``."""
        self._check_fitted()
        return self.plan_from_scene(self.encode_scene(image, state), steps, generator)


__all__ = ["MeanFuserModel", "PLAN_STEPS"]
