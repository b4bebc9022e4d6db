"""The TensorDict face of any other LeRobot policy trained on this package's datasets.

An external peer (issue 5: LeRobot's own ``--policy.type=diffusion``) runs in the same evaluation as
this package's planners without any of our modelling code: ``LeRobotActor`` keeps each env's last
``config.n_obs_steps`` BEV frames and ego states (:class:`~meanfuser_policy.policy.history.EnvHistory`,
reset where ``is_init`` is set), applies the checkpoint's own preprocessor, asks the policy for an action
chunk (``predict_action_chunk``, LeRobot's offline path: the history arrives stacked in the batch) and
executes the chunk's first action, unnormalised by the checkpoint's postprocessor: the flattened plan,
written as ``action`` ``(*B, 8, 3)``. Replanning every step is what every planner here does; a policy
trained with ``n_action_steps = 1`` predicts exactly that action.
"""

from __future__ import annotations

from pathlib import Path

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, OBS_STATE
from meanfuser_policy.eval.policies import ACTION
from meanfuser_policy.model.codec import PLAN_STEPS, POSE_DIM
from meanfuser_policy.policy.history import IS_INIT, EnvHistory, episode_starts
from meanfuser_policy.policy.tensordict_module import env_observation, load_lerobot_policy


class LeRobotActor(TensorDictModuleBase):
    """``td -> td`` writing ``action``; build it with :meth:`from_pretrained`."""

    out_keys = [ACTION]

    def __init__(self, policy, preprocessor, postprocessor) -> None:
        super().__init__()
        self.policy = policy.eval()
        self.policy.reset()
        self.preprocessor, self.postprocessor = preprocessor, postprocessor
        self.frames = int(getattr(policy.config, "n_obs_steps", 1))
        self.in_keys = [OBS_BEV, OBS_STATE] + ([IS_INIT] if self.frames > 1 else [])
        self.reset()

    def reset(self) -> None:
        self._images, self._states = EnvHistory(self.frames), EnvHistory(self.frames)

    @classmethod
    def from_pretrained(cls, path: str | Path, device: str = "cpu", overrides: dict | None = None) -> LeRobotActor:
        return cls(*load_lerobot_policy(path, device, overrides))

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        image, state, batch_shape = env_observation(td)
        start = episode_starts(td, type(self).__name__, self.frames) if self.frames > 1 else torch.ones(len(state), dtype=torch.bool)
        batch = self.preprocessor({OBS_BEV: self._images(image, start), OBS_STATE: self._states(state, start)})
        chunk = self.policy.predict_action_chunk(batch)  # (B, n_action_steps, 24), normalised
        plan = self.postprocessor(chunk[:, 0]).reshape(-1, PLAN_STEPS, POSE_DIM)
        td.set(ACTION, plan.reshape(*batch_shape, PLAN_STEPS, POSE_DIM).to(td.device or plan.device))
        return td
