"""The LeRobotDataset features of the driving demonstrations (DESIGN.md section 4).

Keys starting with ``observation.`` are what a policy may see, except ``observation.bev_semantic``: the
map head's privileged training target, kept under ``observation.*`` only so that LeRobot's processors
pass it to the policy (see :mod:`meanfuser_policy.envs.plan_tracking_env`); ``action`` is the flattened (24,) expert plan; ``meta.*`` keys are per-frame copies of episode metadata so that a training job can filter or
weight frames (LeRobot's ``dataset_to_policy_features`` ignores them as policy inputs).
"""

from __future__ import annotations

from meanfuser_policy.envs.bev import SEMANTIC_CLASSES, BevSpec
from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, LABEL_SEMANTIC, OBS_STATE, STATE_NAMES
from meanfuser_policy.envs.tracker import PLAN_HORIZON_STEPS
from meanfuser_policy.experts.demonstrator import DriverStyle

ACTION = "action"
META_SEED = "meta.seed"
META_STYLE = "meta.style"
META_PERTURBED = "meta.perturbed"

FPS = 2
"""Frames per second: one frame per 0.5 s plan step."""


def plan_feature_names() -> list[str]:
    return [f"{axis}_{k}" for k in range(1, PLAN_HORIZON_STEPS + 1) for axis in ("x", "y", "heading")]


def dataset_features(spec: BevSpec) -> dict[str, dict]:
    """The ``features`` argument of ``LeRobotDataset.create`` for a BEV grid ``spec``."""
    h, w = spec.height_px, spec.width_px
    return {
        OBS_BEV: {"dtype": "image", "shape": (h, w, 3), "names": ["height", "width", "channels"]},
        OBS_STATE: {"dtype": "float32", "shape": (len(STATE_NAMES),), "names": list(STATE_NAMES)},
        LABEL_SEMANTIC: {"dtype": "uint8", "shape": (h, w), "names": ["height", "width"], "classes": list(SEMANTIC_CLASSES)},
        ACTION: {"dtype": "float32", "shape": (PLAN_HORIZON_STEPS * 3,), "names": plan_feature_names()},
        META_SEED: {"dtype": "int64", "shape": (1,), "names": None},
        META_STYLE: {"dtype": "float32", "shape": (len(DriverStyle.names()),), "names": list(DriverStyle.names())},
        META_PERTURBED: {"dtype": "int64", "shape": (1,), "names": None},
    }
