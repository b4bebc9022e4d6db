import json
import os
import subprocess
import sys

import numpy as np
import pytest

import lerobot_policy_meanfuser  # noqa: F401  (registers the env type)
from lerobot.envs.configs import EnvConfig


def test_env_type_makes_lerobot_format_envs():
    cfg = EnvConfig.get_choice_class("highway")(task="merge", episode_length=3)
    vec = cfg.create_envs(n_envs=1)["highway"][0]
    obs, _ = vec.reset(seed=[0])
    assert obs["pixels"]["bev"].shape == (1, 128, 64, 3) and obs["agent_pos"].shape == (1, 7)
    plan = np.stack([np.arange(1, 9) * 12.0, np.zeros(8), np.zeros(8)], 1).reshape(1, -1).astype(np.float32)
    for _ in range(3):
        _, _, terminated, truncated, info = vec.step(plan)
    assert truncated[0] and info["final_info"]["is_success"][0]  # 3 steps on the road, no crash
    with pytest.raises(ValueError, match="--env.task: got 'parking'"):
        EnvConfig.get_choice_class("highway")(task="parking")


def test_lerobot_eval_runs_a_trivial_policy_end_to_end(tmp_path):
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    env_cfg = EnvConfig.get_choice_class("highway")(task="highway", episode_length=2)
    cfg = ACTConfig(
        push_to_hub=False, device="cpu", pretrained_backbone_weights=None, chunk_size=4, n_action_steps=1,
        dim_model=32, n_heads=2, dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=1, use_vae=False,
    )
    policy = make_policy(cfg, env_cfg=env_cfg)
    pre, post = make_pre_post_processors(policy.config, dataset_stats=None)
    ckpt = tmp_path / "policy"
    for part in (policy, pre, post):
        part.save_pretrained(ckpt)
    out = tmp_path / "eval"
    cmd = [
        sys.executable, "-m", "lerobot.scripts.lerobot_eval", f"--policy.path={ckpt}", "--env.type=highway",
        "--env.episode_length=2", "--eval.n_episodes=1", "--eval.batch_size=1", "--policy.device=cpu", f"--output_dir={out}",
    ]
    subprocess.run(cmd, check=True, capture_output=True, env={**os.environ, "HF_HUB_OFFLINE": "1"}, timeout=300)
    info = json.loads((out / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 1
