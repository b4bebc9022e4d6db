"""LeRobot plugin entry point of the MeanFuser policy package.

LeRobot imports installed distributions whose names start with ``lerobot_policy_`` by the module of
exactly that name (DESIGN.md section 2); importing this module registers everything the package adds:
the plan-tracking gymnasium ids, the LeRobot env type ``highway`` (``lerobot-eval --env.type=highway``)
and the policy types ``meanfuser`` (``lerobot-train --policy.type=meanfuser``; LeRobot finds
``MeanFuserPolicy`` and ``make_meanfuser_pre_post_processors`` in the sibling ``modeling_meanfuser`` and
``processor_meanfuser`` modules of :mod:`meanfuser_policy.policy`) and the baselines ``transfuser``
(regression) and ``diffusiondrive`` (truncated anchor diffusion), same layout.
"""

from meanfuser_policy.envs import ENV_IDS, register_envs
from meanfuser_policy.lerobot_env import LEROBOT_ENV_IDS, HighwayEnvConfig
from meanfuser_policy.policy.configuration_diffusiondrive import DiffusionDriveConfig
from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig
from meanfuser_policy.policy.configuration_transfuser import TransFuserConfig

register_envs()

__all__ = ["ENV_IDS", "LEROBOT_ENV_IDS", "HighwayEnvConfig", "DiffusionDriveConfig", "MeanFuserConfig", "TransFuserConfig"]
