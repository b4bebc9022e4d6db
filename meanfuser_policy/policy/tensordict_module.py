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
from meanfuser_policy.policy.history import IS_INIT, EnvHistory, episode_starts
from meanfuser_policy.policy.modeling_bev_planner import BevPlannerPolicy

WEIGHTS = ("planner", "weights")


def check_observation(key: str, value: torch.Tensor) -> None:
    """Raise ``ValueError`` naming the key if an observation holds NaN or inf."""
    if value.is_floating_point() and not torch.isfinite(value).all():
        bad = (~torch.isfinite(value)).nonzero()[0].tolist()
        raise ValueError(f"observation {key!r}: expected finite values, got {value[tuple(bad)].item()} at index {tuple(bad)}")


def env_observation(td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor, torch.Size]:
    """The env's BEV images ``(..., H, W, 3)`` uint8 and ego states ``(..., 7)`` as a policy batch:
    images ``(B, 3, H, W)`` in [0, 1], states ``(B, 7)`` float, and the batch shape ``...`` to restore.
    Raises ``ValueError`` naming the key for a NaN state or a wrongly shaped image."""
    image, state = td.get(OBS_BEV), td.get(OBS_STATE)
    check_observation(OBS_STATE, state)
    if image.shape[-1] != 3 or image.ndim < 3:
        raise ValueError(f"observation {OBS_BEV!r}: expected (..., H, W, 3), got {tuple(image.shape)}")
    image = rearrange(image.reshape(-1, *image.shape[-3:]), "b h w c -> b c h w").float() / 255.0
    return image, state.reshape(-1, state.shape[-1]).float(), state.shape[:-1]


def load_lerobot_policy(path: str | Path, device: str = "cpu", overrides: dict | None = None):
    """``(policy, preprocessor, postprocessor)`` of a ``save_pretrained`` directory; the policy class
    follows the ``type`` of its ``config.json``, as in LeRobot. ``overrides`` replace config fields
    (validated again by the config), e.g. ``{"num_inference_steps": 5}``."""
    from lerobot.configs import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class

    import lerobot_policy_meanfuser  # noqa: F401  (registers this package's policy types)

    config = PreTrainedConfig.from_pretrained(str(path))
    if overrides:
        unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(config)})
        if unknown:
            raise ValueError(f"overrides: {unknown} are not fields of {type(config).__name__}")
        config = dataclasses.replace(config, **overrides)
    policy = get_policy_class(config.type).from_pretrained(str(path), config=config)
    policy.config.device = device
    policy.to(device)
    device_override = {"device_processor": {"device": device}}
    preprocessor, postprocessor = make_pre_post_processors(
        policy.config, pretrained_path=str(path), preprocessor_overrides=device_override, postprocessor_overrides={"device_processor": {"device": "cpu"}}
    )
    return policy, preprocessor, postprocessor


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
        self._history = EnvHistory(self.history_frames)

    def _with_history(self, image: torch.Tensor, td: TensorDictBase) -> torch.Tensor:
        """``(B, 3, H, W)`` current frames -> ``(B, n, 3, H, W)`` with each env's earlier frames."""
        if self.history_frames == 1:
            return image
        return self._history(image, episode_starts(td, type(self).__name__, self.history_frames))

    @classmethod
    def from_pretrained(cls, path: str | Path, device: str = "cpu", overrides: dict | None = None) -> PlannerActor:
        """Load a ``save_pretrained`` directory (:func:`load_lerobot_policy`)."""
        policy, preprocessor, _ = load_lerobot_policy(path, device, overrides)
        return cls(policy, preprocessor)

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        image, state, batch_shape = env_observation(td)
        batch = self.preprocessor({OBS_BEV: self._with_history(image, td), OBS_STATE: state})
        out = self.policy.plan(batch)
        names = {ACTION: "action", PROPOSALS: "proposals", WEIGHTS: "weights"}
        for key in self.out_keys:
            value = out[names[key]]
            td.set(key, value.reshape(*batch_shape, *value.shape[1:]).to(state.device))
        return td
