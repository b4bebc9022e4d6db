"""The plan-tracking driving world on highway-env."""

from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, LABEL_SEMANTIC, OBS_STATE, PlanTrackingEnv
from meanfuser_policy.envs.registration import ENV_IDS, register_envs

register_envs()

__all__ = ["ENV_IDS", "OBS_BEV", "LABEL_SEMANTIC", "OBS_STATE", "PlanTrackingEnv", "register_envs"]
