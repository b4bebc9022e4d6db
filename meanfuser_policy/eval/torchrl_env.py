"""The plan-tracking env as a TorchRL env: ``GymWrapper`` + an info reader with explicit specs.

TorchRL's ``GymEnv``/``GymWrapper`` read nothing from ``info`` unless given a
``default_info_dict_reader`` with numpy values and explicit specs (DESIGN.md section 2); with one, the
metric inputs of every step travel in the tensordict next to the observation. On top come
``StepCounter`` (the time limit as a count of 0.5 s steps) and ``InitTracker`` (marks reset steps).

Keys (batch dims first; ``T = 5`` sub-steps, ``N = max_other_vehicles``): the observation keys of
:mod:`meanfuser_policy.envs.plan_tracking_env`, ``action (8, 3)``, and the info keys of :data:`INFO_SPECS`.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import torch
from torchrl.data import Binary, Composite, Unbounded
from torchrl.envs import Compose, GymWrapper, InitTracker, ParallelEnv, StepCounter, TransformedEnv
from torchrl.envs.gym_like import default_info_dict_reader

from meanfuser_policy.envs.plan_tracking_env import SCENARIO_DURATIONS, SUBSTEPS, PlanTrackingEnv
from meanfuser_policy.envs.tracker import PLAN_DT
from meanfuser_policy.eval.privileged import PrivilegedPlans


def info_specs(max_other_vehicles: int) -> Composite:
    """Specs of the numeric ``info`` entries the metrics need (the ``scenario`` string stays out)."""
    t, n = SUBSTEPS, max_other_vehicles
    f32, boolean = torch.float32, torch.bool
    return Composite(
        {
            "ego_pose": Unbounded((t, 3), dtype=f32),
            "ego_speed": Unbounded((t,), dtype=f32),
            "ego_acceleration": Unbounded((t,), dtype=f32),
            "ego_yaw_rate": Unbounded((t,), dtype=f32),
            "ego_corners_on_road": Binary(n=4, shape=(t, 4), dtype=boolean),
            "lane_id": Unbounded((t,), dtype=torch.int64),
            "lane_lateral_offset": Unbounded((t,), dtype=f32),
            "distance_travelled": Unbounded((t,), dtype=f32),
            "others": Unbounded((t, n, 6), dtype=f32),
            "others_mask": Binary(n=n, shape=(t, n), dtype=boolean),
            "substeps_valid": Binary(n=t, shape=(t,), dtype=boolean),
            "crashed": Binary(n=1, shape=(1,), dtype=boolean),
            "off_road": Binary(n=1, shape=(1,), dtype=boolean),
            "goal_reached": Binary(n=1, shape=(1,), dtype=boolean),
            "time": Unbounded((1,), dtype=f32),
            "episode_seed": Unbounded((1,), dtype=torch.int64),
        },
        shape=(),
    )


INFO_KEYS = tuple(info_specs(1).keys())


class NumpyInfo(gym.Wrapper):
    """Gives TorchRL's info reader what it needs: every entry of :data:`INFO_KEYS` as a numpy array."""

    @staticmethod
    def _convert(info: dict) -> dict:
        out = {}
        for key in INFO_KEYS:
            value = np.atleast_1d(np.asarray(info[key]))
            if np.issubdtype(value.dtype, np.floating):
                value = value.astype(np.float32)
            elif np.issubdtype(value.dtype, np.integer):
                value = value.astype(np.int64)
            out[key] = value
        return out

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._convert(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._convert(info)


def make_base_env(
    scenario: str, env_config: dict | None = None, device: str = "cpu", privileged: bool = True, demonstrator: bool = True
) -> GymWrapper:
    """One ``GymWrapper`` around a :class:`PlanTrackingEnv` with the info reader attached.

    ``privileged`` adds the reference plan and progress, ``demonstrator`` also the demonstrator's plan
    (:class:`PrivilegedPlans`; they dominate the cost of an evaluation step). The evaluation needs them
    for EP, coverage and the reference policies.
    """
    config = {**(env_config or {}), "scenario": scenario}
    gym_env = PlanTrackingEnv(config)
    wrapped = NumpyInfo(PrivilegedPlans(gym_env, demonstrator=demonstrator) if privileged else gym_env)
    env = GymWrapper(wrapped, device=device)
    reader = default_info_dict_reader(list(INFO_KEYS), spec=info_specs(gym_env.config["max_other_vehicles"]))
    env.set_info_dict_reader(reader)
    return env


def make_env(
    scenario: str, env_config: dict | None = None, num_workers: int = 1, device: str = "cpu", privileged: bool = True,
    episode_seeds: list[int] | None = None, demonstrator: bool = True,
) -> TransformedEnv:
    """The evaluation env: ``num_workers`` > 1 runs that many copies in a ``ParallelEnv``.

    ``episode_seeds`` are dealt to the workers round-robin (worker i gets ``seeds[i::num_workers]``) and
    used by their resets in turn, so a collector's automatic resets run exactly those episodes.

    NOTE: ``ParallelEnv`` starts processes; call it under ``if __name__ == "__main__":``.
    """
    env_config = dict(env_config or {})
    duration = env_config.get("duration") or SCENARIO_DURATIONS[scenario]

    def create(worker: int):
        config = dict(env_config)
        if episode_seeds is not None:
            # Workers step in lockstep: one that finishes its seeds early keeps driving its last (spare) seed.
            config["episode_seeds"] = list(episode_seeds[worker::num_workers])
            config["repeat_last_seed"] = True
        return functools.partial(make_base_env, scenario, config, device, privileged, demonstrator)

    base = ParallelEnv(num_workers, [create(i) for i in range(num_workers)]) if num_workers > 1 else create(0)()
    max_steps = int(round(duration / PLAN_DT))
    return TransformedEnv(base, Compose(StepCounter(max_steps=max_steps), InitTracker()))
