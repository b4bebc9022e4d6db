"""Privileged plans in the observation: what the experts would do from the state actually reached.

:class:`PrivilegedPlans` wraps a :class:`~meanfuser_policy.envs.plan_tracking_env.PlanTrackingEnv` and adds,
after every reset and step, computed on the simulator itself (so it works inside ``ParallelEnv`` workers):

- ``privileged.reference_plan (8, 3)`` and ``privileged.reference_progress (1,)``: the reference
  planner's plan and its 4 s progress [m], the normaliser of ego progress (NAVSIM normalises by
  PDM-Closed from the same state);
- ``privileged.demonstrator_plan (8, 3)`` (only with ``demonstrator=True``): the demonstrator's plan
  (default style), the target of the min-L2 coverage of proposals. It costs a second lookahead per
  step, so the evaluation asks for it only for the demonstrator policy and policies with proposals.

The keys are outside ``observation.*`` on purpose: no learned policy may read them. The reference and
demonstrator policies of :mod:`meanfuser_policy.eval.policies` just copy them to ``action``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from meanfuser_policy.envs.tracker import PLAN_HORIZON_STEPS
from meanfuser_policy.experts.demonstrator import Demonstrator
from meanfuser_policy.experts.reference_planner import ReferencePlanner

REFERENCE_PLAN = "privileged.reference_plan"
REFERENCE_PROGRESS = "privileged.reference_progress"
DEMONSTRATOR_PLAN = "privileged.demonstrator_plan"


class PrivilegedPlans(gym.Wrapper):
    """Adds the experts' plans from the current state to the observation dict."""

    def __init__(self, env: gym.Env, demonstrator: bool = True) -> None:
        super().__init__(env)
        plan = spaces.Box(-np.inf, np.inf, (PLAN_HORIZON_STEPS, 3), np.float32)
        extra = {REFERENCE_PLAN: plan, REFERENCE_PROGRESS: spaces.Box(0.0, np.inf, (1,), np.float32)}
        if demonstrator:
            extra[DEMONSTRATOR_PLAN] = plan
        self.observation_space = spaces.Dict({**env.observation_space.spaces, **extra})
        self.reference = ReferencePlanner()
        self.demonstrator = Demonstrator() if demonstrator else None

    def _add(self, obs: dict) -> dict:
        sim = self.env.unwrapped
        plan, progress = self.reference.plan_with_progress(sim)
        out = {**obs, REFERENCE_PLAN: plan.astype(np.float32), REFERENCE_PROGRESS: np.array([progress], dtype=np.float32)}
        if self.demonstrator is not None:
            out[DEMONSTRATOR_PLAN] = self.demonstrator.plan(sim).astype(np.float32)
        return out

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        if self.demonstrator is not None:
            self.demonstrator.reset(self.env.unwrapped)
        return self._add(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._add(obs), reward, terminated, truncated, info
