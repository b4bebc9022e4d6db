"""LeRobot plugin entry point of the MeanFuser policy package.

LeRobot imports installed distributions whose names start with ``lerobot_policy_`` by the module of
exactly that name (DESIGN.md section 2); importing this module registers everything the package adds.
For now that is the plan-tracking driving world (the gymnasium ids of
:mod:`meanfuser_policy.envs.registration`); the policy, its processors and the LeRobot env type join it
in later issues.
"""

from meanfuser_policy.envs import ENV_IDS, register_envs

register_envs()

__all__ = ["ENV_IDS"]
