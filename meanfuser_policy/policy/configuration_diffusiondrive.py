"""``DiffusionDriveConfig``: the DiffusionDrive-style baseline (:mod:`meanfuser_policy.model.diffusiondrive`).

Registered as LeRobot policy type ``diffusiondrive``. Shares the inputs, the scene encoder, the map loss
and the optimiser with MeanFuser (:class:`~meanfuser_policy.policy.configuration_bev_planner.BevPlannerConfig`).
Defaults: the public DiffusionDrive code (DESIGN.md section 6).
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from meanfuser_policy.envs.bev import BevSpec
from meanfuser_policy.policy.configuration_bev_planner import BevPlannerConfig

BETA_SCHEDULES = ("scaled_linear", "linear", "squaredcos_cap_v2")


@PreTrainedConfig.register_subclass("diffusiondrive")
@dataclass
class DiffusionDriveConfig(BevPlannerConfig):
    """DiffusionDrive-style planner configuration (inputs and output: :class:`BevPlannerConfig`)."""

    num_anchors: int = 20
    """k-means anchors = modes = proposals (public code: 20)."""
    kmeans_seed: int = 0
    num_train_timesteps: int = 1000
    beta_schedule: str = "scaled_linear"
    train_max_noise_level: int = 50
    """Training noise levels ``randint(0, 50)`` of the 1000 (truncated diffusion)."""
    inference_noise_level: int = 8
    """The anchors are noised once at this level at inference."""
    inference_steps: int = 2
    inference_step_span: int = 20
    """Denoising timesteps ``round(arange(steps) * span / steps)[::-1]`` (public code: [10, 0])."""
    decoder_layers: int = 2
    decoder_ffn_dim: int = 1024
    point_embed_dim: int = 32
    """Sinusoid width per normalised coordinate of the anchor embedding (here)."""
    cls_loss_weight: float = 10.0
    reg_loss_weight: float = 8.0
    focal_alpha: float = 0.25
    focal_gamma: float = 2.0
    bev_pixels_per_meter: float = BevSpec.pixels_per_meter
    """Geometry of the BEV image, to sample its feature map at trajectory points (the env's default grid)."""
    bev_back_m: float = BevSpec.back_m

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.beta_schedule not in BETA_SCHEDULES:
            raise ValueError(f"beta_schedule: expected one of {BETA_SCHEDULES}, got {self.beta_schedule!r}")
        for name in ("num_anchors", "num_train_timesteps", "train_max_noise_level", "inference_steps", "decoder_layers", "decoder_ffn_dim", "point_embed_dim"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")
        for name in ("train_max_noise_level", "inference_noise_level", "inference_step_span"):
            if not 0 <= getattr(self, name) <= self.num_train_timesteps:
                raise ValueError(f"{name}: expected a noise level in [0, num_train_timesteps = {self.num_train_timesteps}], got {getattr(self, name)}")
        if self.point_embed_dim % 2:
            raise ValueError(f"point_embed_dim: expected an even width, got {self.point_embed_dim}")
        if min(self.cls_loss_weight, self.reg_loss_weight) < 0:
            raise ValueError("cls_loss_weight, reg_loss_weight: expected >= 0")
