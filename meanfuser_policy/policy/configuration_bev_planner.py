"""``BevPlannerConfig``: what every planner of this package shares (MeanFuser and its baselines).

The inputs and output (the BEV image, the ego status, the flattened plan), the scene encoder, the BEV
history, the map auxiliary loss, the optimiser and the checkpoint format. Each planner's own config
(``configuration_meanfuser.py``, ``configuration_transfuser.py``, ...) extends it with its head and is
registered under its LeRobot policy type. Sources of the defaults: DESIGN.md section 5 (the public
MeanFuser code); fields marked "here" are this project's choices for a 128 x 64 BEV and 2 CPU cores.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs import NormalizationMode, PreTrainedConfig
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.optim import AdamWConfig
from lerobot.optim.schedulers import CosineDecayWithWarmupSchedulerConfig

from meanfuser_policy.envs.bev import SEMANTIC_CLASSES, BevSpec
from meanfuser_policy.envs.plan_tracking_env import LABEL_SEMANTIC, OBS_BEV, OBS_STATE, STATE_NAMES
from meanfuser_policy.model.encoder import BACKBONES

FORMAT_VERSION = 1
"""Version of the checkpoint layout; a checkpoint with another version is refused with a clear error."""
ACTION_DIM = 24


def default_input_features(spec: BevSpec | None = None) -> dict[str, PolicyFeature]:
    """The env's and the dataset's policy inputs, for building a config without a dataset."""
    spec = spec or BevSpec()
    return {
        OBS_BEV: PolicyFeature(type=FeatureType.VISUAL, shape=(3, spec.height_px, spec.width_px)),
        OBS_STATE: PolicyFeature(type=FeatureType.STATE, shape=(len(STATE_NAMES),)),
    }


def default_output_features() -> dict[str, PolicyFeature]:
    return {"action": PolicyFeature(type=FeatureType.ACTION, shape=(ACTION_DIM,))}


@dataclass
class BevPlannerConfig(PreTrainedConfig):
    """Shared fields. Inputs: ``observation.images.bev`` and ``observation.state``; output: ``action``,
    the flattened (24,) ego-frame plan; training also reads the map target ``observation.bev_semantic``,
    which the default ``input_features`` leave out of the inputs (LeRobot's ``make_policy`` only fills
    ``input_features`` from the dataset when they are empty)."""

    input_features: dict[str, PolicyFeature] = field(default_factory=default_input_features)
    output_features: dict[str, PolicyFeature] = field(default_factory=default_output_features)

    # Normalisation: images and ego status by dataset mean/std; the plan is modelled raw (each head
    # normalises it itself where it needs to).
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.MEAN_STD,
            "STATE": NormalizationMode.MEAN_STD,
            "ACTION": NormalizationMode.IDENTITY,
        }
    )

    # Scene encoder (here: a small CNN over the 128 x 64 BEV; the paper uses TransFuser's ResNet-34).
    backbone: str = "small_cnn"
    d_model: int = 128
    num_heads: int = 8
    encoder_ffn_dim: int = 512
    encoder_layers: int = 3
    num_context_tokens: int = 30
    """Context tokens from the learned queries (public code: 31 queries, 30 context tokens)."""
    bev_history_frames: int = 1
    """BEV frames the encoder sees, 0.5 s apart, the current one last (here; the paper: the current camera
    frame only). One frame shows where the other cars are but not how fast they go; 2 frames show their
    speed relative to the ego. LeRobot loads the history through ``observation_delta_indices``."""

    # Map auxiliary loss (public code: weight 1).
    map_loss_weight: float = 1.0
    semantic_key: str = LABEL_SEMANTIC
    num_semantic_classes: int = len(SEMANTIC_CLASSES)

    # Optimiser (public code: AdamW 2e-4, weight decay 0, warm-up then cosine to 1e-7).
    optimizer_lr: float = 2e-4
    optimizer_weight_decay: float = 0.0
    optimizer_grad_clip_norm: float = 10.0
    scheduler_warmup_steps: int = 200
    scheduler_decay_steps: int = 20_000
    scheduler_decay_lr: float = 1e-7

    format_version: int = FORMAT_VERSION

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.format_version != FORMAT_VERSION:
            raise ValueError(
                f"format_version: this checkpoint has version {self.format_version}, this package reads "
                f"version {FORMAT_VERSION}; retrain it or use the package version that wrote it"
            )
        if self.backbone not in BACKBONES:
            raise ValueError(f"backbone: expected one of {BACKBONES}, got {self.backbone!r}")
        for name in ("d_model", "num_heads", "encoder_layers", "num_context_tokens", "bev_history_frames"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")
        if self.d_model % self.num_heads:
            raise ValueError(f"num_heads: d_model = {self.d_model} must be divisible by num_heads = {self.num_heads}")
        if self.map_loss_weight < 0:
            raise ValueError(f"map_loss_weight: expected >= 0, got {self.map_loss_weight}")

    def validate_features(self) -> None:
        if OBS_BEV not in self.input_features:
            raise ValueError(f"input_features: the planner needs the BEV image {OBS_BEV!r}, got {sorted(self.input_features)}")
        if OBS_STATE not in self.input_features:
            raise ValueError(f"input_features: the planner needs the ego status {OBS_STATE!r}, got {sorted(self.input_features)}")
        shape = tuple(self.input_features[OBS_BEV].shape)
        if len(shape) != 3 or shape[0] != 3:
            raise ValueError(f"input_features[{OBS_BEV!r}]: expected an RGB image (3, H, W), got {shape}")
        action = self.output_features.get("action")
        if action is None or tuple(action.shape) != (ACTION_DIM,):
            got = None if action is None else tuple(action.shape)
            raise ValueError(f"output_features['action']: expected the flattened plan ({ACTION_DIM},), got {got}")

    def get_optimizer_preset(self) -> AdamWConfig:
        return AdamWConfig(lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay, grad_clip_norm=self.optimizer_grad_clip_norm)

    def get_scheduler_preset(self) -> CosineDecayWithWarmupSchedulerConfig:
        return CosineDecayWithWarmupSchedulerConfig(
            num_warmup_steps=self.scheduler_warmup_steps, num_decay_steps=self.scheduler_decay_steps,
            peak_lr=self.optimizer_lr, decay_lr=self.scheduler_decay_lr,
        )

    @property
    def observation_delta_indices(self) -> list[int] | None:
        """``[-(n - 1), ..., 0]`` dataset steps for ``n = bev_history_frames`` > 1 (LeRobot repeats an
        episode's first frame before its start, as the policies do at an episode's first step)."""
        if self.bev_history_frames == 1:
            return None
        return list(range(1 - self.bev_history_frames, 1))

    @property
    def action_delta_indices(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None
