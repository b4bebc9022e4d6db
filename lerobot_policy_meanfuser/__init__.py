"""LeRobot plugin entry point of the MeanFuser policy package.

LeRobot imports installed distributions whose names start with ``lerobot_policy_`` by the module of
exactly that name (DESIGN.md section 2); importing this module registers everything the package adds:
the plan-tracking gymnasium ids and the LeRobot env type ``highway`` (``lerobot-eval --env.type=highway``).
The policy and its processors join them in a later issue.
"""

from meanfuser_policy.envs import ENV_IDS, register_envs
from meanfuser_policy.lerobot_env import LEROBOT_ENV_IDS, HighwayEnvConfig

register_envs()

__all__ = ["ENV_IDS", "LEROBOT_ENV_IDS", "HighwayEnvConfig"]
