"""The TensorDict face of a trained planner of this package: a module a TorchRL collector can run.

``PlannerActor`` reads the plan-tracking env's observations, applies the checkpoint's own LeRobot
preprocessor (the normalisation it was trained with), plans, and writes:

- ``action``: ``(*B, 8, 3)`` the final ego-frame plan;
- generative planners (``policy.writes_proposals``: MeanFuser, ...) also write
  ``("planner", "proposals")``: ``(*B, K, 8, 3)`` the K proposals (MeanFuser: one per GMN component) and
  ``("planner", "weights")``: ``(*B, K)`` the selector's per-proposal weights (ARM: attention received
  in its last layer; classifier: softmax scores; averaging: 1 / K).

Inputs: ``observation.images.bev`` ``(*B, H, W, 3)`` uint8 and ``observation.state`` ``(*B, 7)`` float,
as the env (:mod:`meanfuser_policy.envs.plan_tracking_env`) emits them; ``*B`` may be empty. A checkpoint
trained with BEV history (``bev_history_frames > 1``) also reads ``is_init`` (torchrl's ``InitTracker``,
as the evaluation env has it) and keeps the last frames of every env in the batch itself: where
``is_init`` is set, an episode starts and its first frame stands in for the earlier ones, as in training.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import torch
from einops import rearrange
from lerobot.policies.factory import make_pre_post_processors
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, OBS_STATE
from meanfuser_policy.eval.policies import ACTION, PROPOSALS
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy

WEIGHTS = ("planner", "weights")
IS_INIT = "is_init"


def check_observation(key: str, value: torch.Tensor) -> None:
    """Raise ``ValueError`` naming the key if an observation holds NaN or inf."""
    if value.is_floating_point() and not torch.isfinite(value).all():
        bad = (~torch.isfinite(value)).nonzero()[0].tolist()
        raise ValueError(f"observation {key!r}: expected finite values, got {value[tuple(bad)].item()} at index {tuple(bad)}")


class PlannerActor(TensorDictModuleBase):
    """``td -> td`` with the keys of the module docstring; build it with :meth:`from_pretrained`."""

    def __init__(self, policy: BevPlannerPolicy, preprocessor) -> None:
        super().__init__()
        self.policy = policy.eval()
        self.preprocessor = preprocessor
        self.history_frames = policy.config.bev_history_frames
        self.in_keys = [OBS_BEV, OBS_STATE] + ([IS_INIT] if self.history_frames > 1 else [])
        self.out_keys = [ACTION] + ([PROPOSALS, WEIGHTS] if policy.writes_proposals else [])
        self.reset()

    def reset(self) -> None:
        """Forget every env's BEV history."""
        self._history: torch.Tensor | None = None  # (B, n - 1, 3, H, W), oldest first

    def _with_history(self, image: torch.Tensor, td: TensorDictBase) -> torch.Tensor:
        """``(B, 3, H, W)`` current frames -> ``(B, n, 3, H, W)`` with each env's earlier frames."""
        n = self.history_frames
        if n == 1:
            return image
        if IS_INIT not in td.keys():
            raise KeyError(
                f"PlannerActor: this checkpoint sees {n} BEV frames and needs {IS_INIT!r} to know where "
                "episodes start; add torchrl.envs.InitTracker() to the env"
            )
        start = td.get(IS_INIT).reshape(-1).to(image.device, torch.bool)
        if self._history is None or self._history.shape[0] != image.shape[0] or self._history.shape[2:] != image.shape[1:]:
            start = torch.ones_like(start)
            self._history = image[:, None].repeat(1, n - 1, 1, 1, 1)
        history = torch.where(start[:, None, None, None, None], image[:, None], self._history)
        frames = torch.cat([history, image[:, None]], dim=1)
        self._history = frames[:, 1:]
        return frames

    @classmethod
    def from_pretrained(cls, path: str | Path, device: str = "cpu", overrides: dict | None = None) -> PlannerActor:
        """Load a ``save_pretrained`` directory (policy + ``policy_preprocessor.json``); the policy class
        follows the ``type`` of its ``config.json``, as in LeRobot. ``overrides`` replace config fields
        (validated again), e.g. ``{"num_inference_steps": 5}`` to sample in 5 steps."""
        from lerobot.configs import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class

        config = PreTrainedConfig.from_pretrained(str(path))
        if overrides:
            unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(config)})
            if unknown:
                raise ValueError(f"overrides: {unknown} are not fields of {type(config).__name__}")
            config = dataclasses.replace(config, **overrides)
        policy = get_policy_class(config.type).from_pretrained(str(path), config=config)
        policy.config.device = device
        policy.to(device)
        preprocessor, _ = make_pre_post_processors(policy.config, pretrained_path=str(path), preprocessor_overrides={"device_processor": {"device": device}})
        return cls(policy, preprocessor)

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        image, state = td.get(OBS_BEV), td.get(OBS_STATE)
        check_observation(OBS_STATE, state)
        if image.shape[-1] != 3 or image.ndim < 3:
            raise ValueError(f"observation {OBS_BEV!r}: expected (..., H, W, 3), got {tuple(image.shape)}")
        batch_shape = state.shape[:-1]
        image = rearrange(image.reshape(-1, *image.shape[-3:]), "b h w c -> b c h w").float() / 255.0
        image = self._with_history(image, td)
        batch = self.preprocessor({OBS_BEV: image, OBS_STATE: state.reshape(-1, state.shape[-1]).float()})
        out = self.policy.plan(batch)
        names = {ACTION: "action", PROPOSALS: "proposals", WEIGHTS: "weights"}
        for key in self.out_keys:
            value = out[names[key]]
            td.set(key, value.reshape(*batch_shape, *value.shape[1:]).to(state.device))
        return td
