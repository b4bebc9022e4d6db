"""DiffusionDrive-style baseline: truncated diffusion from k-means anchors, a cascade decoder, argmax score.

DiffusionDrive (DESIGN.md section 6) on this package's scene encoder, so that only the planning head
differs from MeanFuser. Per scene:

1. ``num_anchors`` (20) k-means anchors of the training plans' x, y (fitted when training starts, stored
   as buffers), normalised to [-1, 1] by the training plans' range (NAVSIM's code: fixed NAVSIM ranges);
2. training: the anchors noised at a level ``t ~ randint(0, train_max_noise_level = 50)`` of a 1000-step
   DDIM schedule (diffusers' ``DDIMScheduler``, scaled-linear betas, clean-sample prediction), clamped;
   inference: noised once at ``inference_noise_level`` (8), then ``inference_steps`` (2) denoising passes
   at timesteps ``round(arange(steps) * span / steps)[::-1]`` = [10, 0], each a DDIM step with the
   predicted clean sample (the public code's exact call pattern: ``set_timesteps(1000)``);
3. the cascade decoder (``decoder_layers`` = 2), per layer and mode: the BEV feature map sampled at the
   mode's 8 points, cross-attention to the context tokens and to the ego token, an FFN, a time
   modulation (scale and shift from the noise level), then a score and a pose offset (x, y added to the
   points, heading ``tanh * pi``); the next layer starts from the detached refined points;
4. loss on every layer: sigmoid focal loss (torchvision) on the scores with the anchor nearest the expert
   plan as the positive (weight 10) + L1 between that mode's poses and the plan (weight 8); the map
   head's cross-entropy as for MeanFuser;
5. output: the argmax-scored mode; all modes are the proposals, their sigmoid scores the weights.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F
from diffusers import DDIMScheduler
from einops import rearrange
from torch import Tensor, nn
from torchvision.ops import sigmoid_focal_loss

from meanfuser_policy.model.attention import Attention, init_weights
from meanfuser_policy.model.codec import PLAN_STEPS, POSE_DIM, check_plans
from meanfuser_policy.model.encoder import MapHead, SceneEncoder
from meanfuser_policy.model.head import sinusoid
from meanfuser_policy.model.priors import kmeans


def sample_bev(feature_map: Tensor, points: Tensor, image_hw: tuple[int, int], pixels_per_meter: float, back_m: float) -> Tensor:
    """Bilinear samples ``(B, M, S, D)`` of ``feature_map (B, D, h, w)`` at ego-frame ``points (B, M, S, 2)``.

    The feature map covers the BEV image (``image_hw`` pixels, ego heading up, ego ``back_m`` above the
    bottom edge); points outside it read zeros.
    """
    height, width = image_hw
    col = width / 2 - points[..., 1] * pixels_per_meter
    row = height - (back_m + points[..., 0]) * pixels_per_meter
    grid = torch.stack([col / width * 2 - 1, row / height * 2 - 1], dim=-1)
    sampled = F.grid_sample(feature_map, grid.to(feature_map.dtype), mode="bilinear", padding_mode="zeros", align_corners=False)
    return rearrange(sampled, "b d m s -> b m s d")


class CascadeLayer(nn.Module):
    """One decoder layer (step 3 of the module docstring): ``(features, points) -> (features, poses, scores)``."""

    def __init__(self, d_model: int, num_heads: int, ffn_dim: int) -> None:
        super().__init__()
        self.point_features = nn.Linear(PLAN_STEPS * d_model, d_model)
        self.context_attn = Attention(d_model, num_heads)
        # Cross-attention to the single ego token: softmax over one key is 1, so it is out(value(ego)).
        self.ego_attn = nn.Sequential(nn.Linear(d_model, d_model), nn.Linear(d_model, d_model))
        self.ffn = nn.Sequential(nn.Linear(d_model, ffn_dim), nn.ReLU(), nn.Linear(ffn_dim, d_model))
        self.norms = nn.ModuleList(nn.LayerNorm(d_model) for _ in range(4))
        self.time_modulation = nn.Sequential(nn.Mish(), nn.Linear(d_model, 2 * d_model))
        self.score = nn.Sequential(nn.Linear(d_model, d_model), nn.ReLU(), nn.Linear(d_model, 1))
        self.offset = nn.Sequential(nn.Linear(d_model, d_model), nn.ReLU(), nn.Linear(d_model, PLAN_STEPS * POSE_DIM))

    def forward(self, x: Tensor, points: Tensor, bev_samples: Tensor, context: Tensor, ego: Tensor, time: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        x = self.norms[0](x + self.point_features(rearrange(bev_samples, "b m s d -> b m (s d)")))
        x = self.norms[1](x + self.context_attn(x, context)[0])
        x = self.norms[2](x + self.ego_attn(ego)[:, None])
        x = self.norms[3](x + self.ffn(x))
        scale, shift = self.time_modulation(time)[:, None].chunk(2, dim=-1)
        x = x * (1 + scale) + shift
        offset = rearrange(self.offset(x), "b m (s c) -> b m s c", c=POSE_DIM)
        poses = torch.cat([points + offset[..., :2], torch.tanh(offset[..., 2:]) * math.pi], dim=-1)
        return x, poses, self.score(x)[..., 0]


class DiffusionDriveModel(nn.Module):
    """``config`` is a :class:`~meanfuser_policy.policy.configuration_diffusiondrive.DiffusionDriveConfig`."""

    def __init__(self, config, image_shape: tuple[int, int, int], state_dim: int) -> None:
        super().__init__()
        c = self.config = config
        self.image_hw = tuple(image_shape[1:])
        self.encoder = SceneEncoder(
            image_shape, state_dim, c.backbone, c.d_model, c.num_heads, c.encoder_ffn_dim, c.num_context_tokens, c.encoder_layers
        )
        self.point_embed_dim = c.point_embed_dim
        self.anchor_encoder = nn.Sequential(
            nn.Linear(PLAN_STEPS * 2 * c.point_embed_dim, c.d_model), nn.ReLU(), nn.Linear(c.d_model, c.d_model)
        )
        self.time_mlp = nn.Sequential(nn.Linear(c.d_model, 4 * c.d_model), nn.Mish(), nn.Linear(4 * c.d_model, c.d_model))
        self.layers = nn.ModuleList(CascadeLayer(c.d_model, c.num_heads, c.decoder_ffn_dim) for _ in range(c.decoder_layers))
        init_weights(self.layers)
        self.map_head = MapHead(c.d_model, c.num_semantic_classes)
        self.register_buffer("anchors", torch.zeros(c.num_anchors, PLAN_STEPS, 2))
        self.register_buffer("xy_low", torch.full((2,), -1.0))
        self.register_buffer("xy_high", torch.ones(2))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))
        self.scheduler = DDIMScheduler(num_train_timesteps=c.num_train_timesteps, beta_schedule=c.beta_schedule, prediction_type="sample")
        self.scheduler.set_timesteps(c.num_train_timesteps)  # the public code's setting: DDIM steps of one level

    @torch.no_grad()
    def fit_on_plans(self, plans: Tensor) -> Tensor:
        """k-means anchors and the normalisation range from the training plans ``(N, 8, 3)``; returns labels."""
        check_plans(plans, "plans")
        xy = plans[..., :2]
        centres, labels = kmeans(rearrange(xy, "n s c -> n (s c)"), self.config.num_anchors, seed=self.config.kmeans_seed)
        self.anchors.copy_(rearrange(centres, "k (s c) -> k s c", c=2))
        self.xy_low.copy_(xy.amin((0, 1)) - 1.0)
        self.xy_high.copy_(xy.amax((0, 1)) + 1.0)
        self.fitted.fill_(True)
        return labels

    def _check_fitted(self) -> None:
        if not bool(self.fitted):
            raise RuntimeError("DiffusionDrive: the anchors are not fitted; train from a dataset (they are fitted on its plans) or load a trained checkpoint")

    def normalize(self, xy: Tensor) -> Tensor:
        return 2 * (xy - self.xy_low) / (self.xy_high - self.xy_low) - 1

    def denormalize(self, z: Tensor) -> Tensor:
        return (z + 1) / 2 * (self.xy_high - self.xy_low) + self.xy_low

    def decode(self, points: Tensor, level: Tensor, enc: dict[str, Tensor]) -> list[tuple[Tensor, Tensor]]:
        """Poses ``(B, A, 8, 3)`` and scores ``(B, A)`` of every cascade layer, from noisy ``points (B, A, 8, 2)``."""
        emb = sinusoid(rearrange(self.normalize(points), "b a s c -> (b a s c)"), self.point_embed_dim)
        x = self.anchor_encoder(rearrange(emb, "(b a s c) e -> b a (s c e)", b=points.shape[0], a=points.shape[1], s=PLAN_STEPS))
        time = self.time_mlp(sinusoid(level.to(points.dtype), self.config.d_model))
        outputs = []
        for layer in self.layers:
            samples = sample_bev(enc["feature_map"], points, self.image_hw, self.config.bev_pixels_per_meter, self.config.bev_back_m)
            x, poses, scores = layer(x, points, samples, enc["context"], enc["ego_token"], time)
            outputs.append((poses, scores))
            points = poses[..., :2].detach()
        return outputs

    def _noised_anchors(self, batch: int, level: Tensor, generator=None) -> Tensor:
        z = self.normalize(self.anchors)[None].expand(batch, -1, -1, -1)
        noise = torch.randn(z.shape, generator=generator, device=z.device, dtype=z.dtype)
        return self.scheduler.add_noise(z, noise, level.cpu()).to(z.dtype)

    def compute_loss(self, image: Tensor, state: Tensor, plans: Tensor, semantic: Tensor | None) -> tuple[Tensor, dict[str, float]]:
        """Total loss and its parts for ``plans (B, 8, 3)`` and ``semantic (B, H, W)`` class indices."""
        self._check_fitted()
        check_plans(plans, "action")
        c = self.config
        enc = self.encode_scene(image, state)
        batch = plans.shape[0]
        level = torch.randint(0, c.train_max_noise_level, (batch,), device=plans.device)
        points = self.denormalize(self._noised_anchors(batch, level).clamp(-1, 1))
        positive = (self.anchors[None] - plans[:, None, :, :2]).norm(dim=-1).mean(-1).argmin(1)  # (B,)
        target = F.one_hot(positive, c.num_anchors).to(plans.dtype)
        loss_cls = loss_reg = plans.new_zeros(())
        for poses, scores in self.decode(points, level, enc):
            loss_cls = loss_cls + sigmoid_focal_loss(scores, target, alpha=c.focal_alpha, gamma=c.focal_gamma, reduction="mean")
            loss_reg = loss_reg + F.l1_loss(poses[torch.arange(batch), positive], plans)
        total = c.cls_loss_weight * loss_cls + c.reg_loss_weight * loss_reg
        parts = {"loss_score": loss_cls.item(), "loss_trajectory": loss_reg.item()}
        total = self.map_head.add_loss(total, parts, enc["feature_map"], semantic, c.map_loss_weight)
        return total, parts

    def inference_timesteps(self) -> list[int]:
        """The denoising passes' timesteps (public code: ``round(arange(2) * 20 / 2)[::-1]`` = [10, 0])."""
        c = self.config
        return np.round(np.arange(c.inference_steps) * c.inference_step_span / c.inference_steps)[::-1].astype(int).tolist()

    def encode_scene(self, image: Tensor, state: Tensor) -> dict[str, Tensor]:
        return self.encoder(image, state)

    @torch.no_grad()
    def plan_from_scene(self, enc: dict[str, Tensor], generator=None) -> dict[str, Tensor]:
        """The planning head: truncated denoising of the anchors, then the best-scored mode."""
        self._check_fitted()
        batch, device = enc["ego_token"].shape[0], enc["ego_token"].device
        z = self._noised_anchors(batch, torch.full((batch,), self.config.inference_noise_level), generator)
        for k in self.inference_timesteps():
            poses, scores = self.decode(self.denormalize(z.clamp(-1, 1)), torch.full((batch,), k, device=device), enc)[-1]
            z = self.scheduler.step(model_output=self.normalize(poses[..., :2]), timestep=k, sample=z).prev_sample
        best = scores.argmax(1)
        return {"action": poses[torch.arange(batch), best], "proposals": poses, "weights": torch.sigmoid(scores)}

    @torch.no_grad()
    def plan(self, image: Tensor, state: Tensor, generator=None) -> dict[str, Tensor]:
        """``action (B, 8, 3)`` (the best-scored mode), ``proposals (B, A, 8, 3)``, ``weights (B, A)``."""
        self._check_fitted()
        return self.plan_from_scene(self.encode_scene(image, state), generator)
