"""``MeanFuserConfig``: every MeanFuser hyperparameter and quirk of the public code, as a named field.

Registered as LeRobot policy type ``meanfuser`` (``lerobot-train --policy.type=meanfuser``). The inputs,
the scene encoder, the map loss and the optimiser are shared with the baselines
(:class:`~meanfuser_policy.policy.configuration_bev_planner.BevPlannerConfig`); this file adds the GMN
prior, the MeanFlow head and objective and the selector. Sources of the defaults: DESIGN.md section 5.
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from meanfuser_policy.model.meanflow import LOSS_TYPES, MeanFlowConfig
from meanfuser_policy.policy.configuration_bev_planner import BevPlannerConfig

PRIORS = ("gmn", "gaussian")
GMN_METHODS = ("kmeans", "manual")
SELECTORS = ("arm", "classifier", "average", "residual_arm")


@PreTrainedConfig.register_subclass("meanfuser")
@dataclass
class MeanFuserConfig(BevPlannerConfig):
    """MeanFuser policy configuration (inputs and output: :class:`BevPlannerConfig`)."""

    # Prior (GMN).
    prior: str = "gmn"
    """``"gmn"`` (MeanFuser) or ``"gaussian"`` (standard normal, ablation M0)."""
    gmn_method: str = "kmeans"
    """``"kmeans"`` (public code) or ``"manual"`` (the paper's hand-made modes)."""
    num_proposals: int = 8
    """K: GMN components = proposals per scene (public code: 8)."""
    gmn_std: float = 0.1
    """Fixed std of every GMN component (public code)."""
    gmn_mean_scale: float = 0.5
    """Factor on the GMN means (public code)."""
    kmeans_seed: int = 0

    # MeanFlow head and objective.
    head_ffn_dim: int = 1024
    time_mu: float = -0.4
    time_sigma: float = 1.0
    prob_r_eq_t: float = 0.5
    """Share of samples with r = t (MeanFuser 0.5; 1.0 is plain flow matching)."""
    jvp_mode: str = "func"
    """``"func"`` (torch.func.jvp, forward mode) or ``"autograd"`` (the official double-backward path)."""
    meanflow_loss: str = "l1"
    """``"l1"`` (MeanFuser) or ``"adaptive_l2"`` (MeanFlow's adaptive weighting)."""
    adaptive_power: float = 1.0
    adaptive_eps: float = 1e-3
    num_inference_steps: int = 1
    sampler_mean_velocity: bool = True
    """Query u(z, t_next, t) when sampling (MeanFlow); False gives plain flow matching's Euler steps."""

    # Selector.
    selector: str = "arm"
    """``"arm"`` (MeanFuser), ``"classifier"`` (M0/M1), ``"average"`` (M3) or ``"residual_arm"`` (not in the
    paper: the ARM's plan anchored on its score-weighted proposals, :class:`~meanfuser_policy.model.selectors.ResidualReconstruction`)."""
    arm_layers: int = 3
    arm_ffn_dim: int = 512
    arm_hidden_dim: int = 1024
    """First hidden layer of the ARM's reconstruction MLP over the K flattened tokens (public code: 1024)."""

    # Losses (public code: 7 / 2, and 1 for the map: ``map_loss_weight``).
    meanflow_loss_weight: float = 7.0
    selector_loss_weight: float = 2.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, allowed in (("prior", PRIORS), ("gmn_method", GMN_METHODS), ("selector", SELECTORS), ("meanflow_loss", LOSS_TYPES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name}: expected one of {allowed}, got {getattr(self, name)!r}")
        for name in ("num_proposals", "num_inference_steps", "arm_layers"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")
        self.meanflow_config()  # validates the MeanFlow fields
        if self.prior == "gmn" and self.gmn_std <= 0:
            raise ValueError(f"gmn_std: expected > 0, got {self.gmn_std}")
        if min(self.meanflow_loss_weight, self.selector_loss_weight) < 0:
            raise ValueError("loss weights: expected >= 0")

    def meanflow_config(self) -> MeanFlowConfig:
        """The objective's settings (:mod:`meanfuser_policy.model.meanflow`), validated there."""
        return MeanFlowConfig(
            self.time_mu, self.time_sigma, self.prob_r_eq_t, self.jvp_mode, self.meanflow_loss, self.adaptive_power, self.adaptive_eps
        )
