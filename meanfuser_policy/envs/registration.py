"""Gymnasium ids of the plan-tracking scenarios.

Importing :mod:`meanfuser_policy.envs` registers them; without that import, gymnasium's module prefix
does it: ``gymnasium.make("meanfuser_policy.envs:meanfuser/Highway-v0")`` (gymnasium 1.x has no plugin
entry points).
"""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {
    "highway": "meanfuser/Highway-v0",
    "merge": "meanfuser/Merge-v0",
    "roundabout": "meanfuser/Roundabout-v0",
    "intersection": "meanfuser/Intersection-v0",
}
"""Scenario name -> gymnasium id."""


def register_envs() -> None:
    """Register every id once (idempotent)."""
    for scenario, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="meanfuser_policy.envs.plan_tracking_env:PlanTrackingEnv",
                kwargs={"scenario": scenario},
            )
