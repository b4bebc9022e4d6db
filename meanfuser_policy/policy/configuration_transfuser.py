"""``TransFuserConfig``: the TransFuser-style regression baseline (:mod:`meanfuser_policy.model.transfuser`).

Registered as LeRobot policy type ``transfuser`` (``lerobot-train --policy.type=transfuser``). It shares
the inputs, the scene encoder, the map loss and the optimiser with MeanFuser
(:class:`~meanfuser_policy.policy.configuration_bev_planner.BevPlannerConfig`), so a benchmark row
differs from MeanFuser's only in the planning head. Defaults: NAVSIM's TransFuser (DESIGN.md section 6).
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from meanfuser_policy.policy.configuration_bev_planner import BevPlannerConfig


@PreTrainedConfig.register_subclass("transfuser")
@dataclass
class TransFuserConfig(BevPlannerConfig):
    """TransFuser-style planner configuration (inputs and output: :class:`BevPlannerConfig`)."""

    head_ffn_dim: int = 1024
    """Hidden width of the trajectory MLP (NAVSIM TransFuser: 1024)."""
    trajectory_loss_weight: float = 10.0
    """Weight of the L1 plan loss (NAVSIM TransFuser: 10); the map loss keeps ``map_loss_weight``."""
    normalize_targets: bool = True
    """Predict x, y in units of the training plans' per-pose mean and std (here); False: NAVSIM's raw
    metres. The L1 loss is in metres either way."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.head_ffn_dim < 1:
            raise ValueError(f"head_ffn_dim: expected >= 1, got {self.head_ffn_dim}")
        if self.trajectory_loss_weight <= 0:
            raise ValueError(f"trajectory_loss_weight: expected > 0, got {self.trajectory_loss_weight}")
