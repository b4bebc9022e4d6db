"""``make_meanfuser_pre_post_processors``: LeRobot's default pipeline (rename, batch, device, normalise
images and ego status by the dataset's statistics; the plan passes through unnormalised, as the
config's ``normalization_mapping`` says)."""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline, make_default_pre_post_processors

from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig


def make_meanfuser_pre_post_processors(
    config: MeanFuserConfig, dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None
) -> tuple[PolicyProcessorPipeline[dict[str, Any], dict[str, Any]], PolicyProcessorPipeline[PolicyAction, PolicyAction]]:
    return make_default_pre_post_processors(config, dataset_stats)
