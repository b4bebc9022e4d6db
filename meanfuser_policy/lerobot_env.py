"""The plan-tracking scenarios as a LeRobot env type: ``lerobot-eval --env.type=highway --env.task=merge``.

LeRobot's evaluation reads observations as ``{"pixels": {name: image}, "agent_pos": state}`` (its
``preprocess_observation``) and sends flat actions ``(B, action_dim)``. :class:`LeRobotFormat` gives the
plan-tracking env that face: ``pixels/bev`` becomes ``observation.images.bev`` and ``agent_pos`` becomes
``observation.state`` (the dataset's keys), the action is the flattened ``(24,)`` plan, and the episode's
``is_success`` is "ended without a crash and on the road".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig

from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, OBS_STATE, STATE_NAMES, PlanTrackingEnv
from meanfuser_policy.envs.scenarios import SCENARIOS
from meanfuser_policy.envs.tracker import PLAN_DT, PLAN_HORIZON_STEPS

LEROBOT_ENV_IDS = {name: f"meanfuser/LeRobot{name.capitalize()}-v0" for name in SCENARIOS}
"""Scenario -> gymnasium id of its LeRobot-format env."""


class LeRobotFormat(gym.Wrapper):
    """Observation and action in LeRobot's env layout (see the module docstring)."""

    def __init__(self, env: PlanTrackingEnv) -> None:
        super().__init__(env)
        bev = env.observation_space[OBS_BEV]
        self.observation_space = spaces.Dict(
            {"pixels": spaces.Dict({"bev": bev}), "agent_pos": spaces.Box(-np.inf, np.inf, (len(STATE_NAMES),), np.float32)}
        )
        self.action_space = spaces.Box(-np.inf, np.inf, (PLAN_HORIZON_STEPS * 3,), np.float32)
        self.task_description = env.scenario

    @staticmethod
    def _convert(obs: dict) -> dict:
        return {"pixels": {"bev": obs[OBS_BEV]}, "agent_pos": obs[OBS_STATE]}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self._convert(obs), {"is_success": False}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        out = {key: info[key] for key in ("crashed", "off_road", "goal_reached", "time")}
        out["is_success"] = bool((terminated or truncated) and not info["crashed"] and not info["off_road"])
        return self._convert(obs), reward, terminated, truncated, out


def make_lerobot_env(scenario: str = "highway", **config) -> LeRobotFormat:
    """Entry point of the ``meanfuser/LeRobot*-v0`` ids."""
    return LeRobotFormat(PlanTrackingEnv({**config, "scenario": scenario}))


def register_lerobot_envs() -> None:
    for scenario, env_id in LEROBOT_ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=f"{__name__}:make_lerobot_env", kwargs={"scenario": scenario})


@EnvConfig.register_subclass("highway")
@dataclass
class HighwayEnvConfig(EnvConfig):
    """LeRobot env config of the plan-tracking world; ``task`` is the scenario name."""

    task: str | None = "highway"
    fps: int = int(round(1 / PLAN_DT))
    episode_length: int = 60  # [steps of 0.5 s]
    features: dict[str, PolicyFeature] = field(
        default_factory=lambda: {
            "action": PolicyFeature(type=FeatureType.ACTION, shape=(PLAN_HORIZON_STEPS * 3,)),
            "agent_pos": PolicyFeature(type=FeatureType.STATE, shape=(len(STATE_NAMES),)),
            "pixels/bev": PolicyFeature(type=FeatureType.VISUAL, shape=(128, 64, 3)),
        }
    )
    features_map: dict[str, str] = field(
        default_factory=lambda: {"action": "action", "agent_pos": OBS_STATE, "pixels/bev": OBS_BEV}
    )

    def __post_init__(self) -> None:
        if self.task not in SCENARIOS:
            raise ValueError(f"--env.task: got {self.task!r}, expected one of {sorted(SCENARIOS)}")
        if self.episode_length < 1:
            raise ValueError(f"--env.episode_length: expected >= 1 steps, got {self.episode_length}")

    @property
    def package_name(self) -> str:
        return __name__

    @property
    def gym_id(self) -> str:
        return LEROBOT_ENV_IDS[self.task]

    @property
    def gym_kwargs(self) -> dict:
        return {"max_episode_steps": self.episode_length, "duration": self.episode_length * PLAN_DT}


register_lerobot_envs()
