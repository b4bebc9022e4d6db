"""``BevPlannerPolicy``: the LeRobot policy shell every planner of this package shares.

Subclasses (``MeanFuserPolicy``, ``TransFuserPolicy``, ...) give ``build_model()``: an ``nn.Module`` with
``fit_on_plans(plans (N, 8, 3))`` (statistics of the training plans: MeanFuser's codec and prior,
TransFuser's target scale, DiffusionDrive's anchors; fitted here when ``lerobot-train`` passes the
dataset's metadata, then saved as buffers), ``compute_loss(image, state, plans, semantic) -> (loss, parts)``,
``encode_scene(image, state) -> enc``, ``plan_from_scene(enc) -> dict`` (the planning head) and
``plan(image, state) -> dict`` holding ``action (B, 8, 3)`` and, for generative planners,
``proposals (B, K, 8, 3)`` and ``weights (B, K)``.

Batches arrive preprocessed by the planner's processor (LeRobot's default pipeline):
``observation.images.bev`` ``(B, 3, H, W)`` and ``observation.state`` ``(B, 7)`` normalised, ``action``
``(B, 24)`` raw, and in training ``observation.bev_semantic`` ``(B, H, W)`` class indices. With
``bev_history_frames = n > 1`` LeRobot's loader adds a time axis to every observation feature
(``(B, n, 3, H, W)``, oldest first); the frames reach the encoder stacked as channels, the ego status and
the label are the current ones. Online (``select_action``, as ``lerobot-eval`` calls it) the policy keeps
the last ``n`` frames itself and ``reset`` forgets them; an episode's first frame stands in for the
frames before it, as in training.
"""

from __future__ import annotations

import logging
from collections import deque
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from einops import rearrange
from lerobot.policies.pretrained import PreTrainedPolicy
from torch import Tensor, nn

from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, OBS_STATE
from meanfuser_policy.model.codec import PLAN_STEPS, POSE_DIM
from meanfuser_policy.policy.configuration_bev_planner import BevPlannerConfig

logger = logging.getLogger(__name__)


def dataset_plans(root: str | Path, key: str = "action") -> Tensor:
    """Every plan ``(N, 8, 3)`` of a local LeRobotDataset, read from its parquet files."""
    files = sorted(Path(root).glob("data/**/*.parquet"))
    if not files:
        raise FileNotFoundError(f"dataset root {root}: no data/**/*.parquet files to fit the planner's plan statistics on")
    columns = []
    for f in files:
        if key not in pq.read_schema(f).names:
            raise KeyError(f"dataset {root}: file {f.name} has no feature {key!r}; the planner needs the expert plan")
        columns.append(np.asarray(pq.read_table(f, columns=[key]).column(key).to_pylist(), dtype=np.float32))
    plans = np.concatenate(columns)
    if plans.ndim != 2 or plans.shape[1] != PLAN_STEPS * POSE_DIM:
        raise ValueError(f"dataset {root}: feature {key!r} has shape {plans.shape[1:]}, expected ({PLAN_STEPS * POSE_DIM},)")
    return torch.from_numpy(plans).reshape(-1, PLAN_STEPS, POSE_DIM)


class BevPlannerPolicy(PreTrainedPolicy):
    """Shared LeRobot face; see the module docstring."""

    config_class = BevPlannerConfig
    name = "bev_planner"
    writes_proposals = False
    """Whether ``plan`` returns ``proposals`` and ``weights`` (the TensorDict face then writes them)."""
    model: nn.Module

    def __init__(self, config: BevPlannerConfig, dataset_stats=None, dataset_meta=None, **kwargs) -> None:
        super().__init__(config)
        config.validate_features()
        self.model = self.build_model()
        self.reset()
        if dataset_meta is not None and getattr(dataset_meta, "root", None) is not None:
            plans = dataset_plans(dataset_meta.root)
            self.model.fit_on_plans(plans)
            logger.info("%s: fitted on the %d plans of %s", self.name, len(plans), dataset_meta.root)

    def build_model(self) -> nn.Module:
        raise NotImplementedError(f"{type(self).__name__}: a planner policy builds its model in build_model()")

    def encoder_image_shape(self) -> tuple[int, int, int]:
        """``(3 n, H, W)``: the encoder sees the ``n`` BEV frames stacked as channels."""
        channels, height, width = self.config.input_features[OBS_BEV].shape
        return channels * self.config.bev_history_frames, height, width

    def state_dim(self) -> int:
        return self.config.input_features[OBS_STATE].shape[0]

    def get_optim_params(self):
        return self.parameters()

    def reset(self) -> None:
        """Forget the BEV history of the previous episode (``select_action`` keeps it)."""
        self._frames: deque[Tensor] = deque(maxlen=self.config.bev_history_frames)

    def _inputs(self, batch: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """The encoder's inputs: BEV frames as channels ``(B, 3 n, H, W)`` and the current ego status."""
        n = self.config.bev_history_frames
        image, state = batch[OBS_BEV], batch[OBS_STATE]
        if n == 1:
            if image.ndim != 4:
                raise ValueError(f"batch[{OBS_BEV!r}]: expected (B, 3, H, W), got {tuple(image.shape)}")
            return image, state
        if image.ndim != 5 or image.shape[1] != n:
            raise ValueError(
                f"batch[{OBS_BEV!r}]: bev_history_frames = {n} expects (B, {n}, 3, H, W), got {tuple(image.shape)}"
            )
        return rearrange(image, "b t c h w -> b (t c) h w"), state[:, -1] if state.ndim == 3 else state

    def _semantic(self, batch: dict[str, Tensor]) -> Tensor | None:
        """The current semantic label ``(B, H, W)``, whatever time or channel axes the loader added."""
        label = batch.get(self.config.semantic_key)
        if label is None:
            return None
        while label.ndim > 3:
            label = label[:, -1]
        return label.long()

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        for key in (OBS_BEV, OBS_STATE, "action"):
            if key not in batch:
                raise KeyError(f"{self.name} batch: missing {key!r}; got {sorted(batch)}")
        plans = rearrange(batch["action"], "b (s c) -> b s c", c=POSE_DIM)
        return self.model.compute_loss(*self._inputs(batch), plans, self._semantic(batch))

    @torch.no_grad()
    def plan(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """``action (B, 8, 3)`` (and ``proposals``, ``weights`` if the planner has them) for a
        preprocessed batch (with history: the frames ``(B, n, 3, H, W)``)."""
        return self.model.plan(*self._inputs(batch))

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The plan as a one-step chunk ``(B, 1, 24)``: one env step executes a whole plan."""
        return rearrange(self.plan(batch)["action"], "b s c -> b 1 (s c)")

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The flattened plan ``(B, 24)`` for the current frame ``(B, 3, H, W)``, with the kept history."""
        n = self.config.bev_history_frames
        if n > 1:
            image = batch[OBS_BEV]
            self._frames.extend([image] * (n if not self._frames else 1))
            batch = {**batch, OBS_BEV: torch.stack(list(self._frames), dim=1)}
        return self.predict_action_chunk(batch)[:, 0]
