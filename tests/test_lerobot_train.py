"""`lerobot-train --policy.type=meanfuser` end to end: train, resume, evaluate with `lerobot-eval`."""

import json
import os
import subprocess
import sys

import pytest

from meanfuser_policy.data.episodes import PerturbationConfig
from meanfuser_policy.data.record import record

SMALL = [
    "--policy.d_model=32", "--policy.num_heads=4", "--policy.encoder_ffn_dim=64", "--policy.head_ffn_dim=64",
    "--policy.arm_ffn_dim=64", "--policy.num_context_tokens=6", "--policy.encoder_layers=1", "--policy.arm_layers=1",
    "--policy.num_proposals=4",
]


def run(args, timeout=300):
    out = subprocess.run(args, capture_output=True, text=True, env={**os.environ, "HF_HUB_OFFLINE": "1"}, timeout=timeout)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout + out.stderr


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds") / "demos"
    record(root, "local/demos", ["highway"], episodes=2, env_config={"duration": 6.0}, perturbation=PerturbationConfig(prob=0.0))
    return root


def test_train_resume_and_evaluate(dataset, tmp_path):
    out = tmp_path / "train"
    log = run([
        sys.executable, "-m", "lerobot.scripts.lerobot_train", "--policy.type=meanfuser", "--dataset.repo_id=local/demos",
        f"--dataset.root={dataset}", "--policy.push_to_hub=false", "--policy.device=cpu", "--steps=2", "--batch_size=4",
        "--save_freq=2", "--log_freq=1", "--num_workers=0", "--wandb.enable=false", f"--output_dir={out}", *SMALL,
    ])
    assert "loss_map" in log  # the semantic target reached the policy through LeRobot's processors
    assert "meanfuser: fitted on the" in log  # the codec and the GMN saw the dataset's plans
    last = out / "checkpoints" / "last" / "pretrained_model"
    assert (last / "model.safetensors").exists()
    log = run([
        sys.executable, "-m", "lerobot.scripts.lerobot_train", f"--config_path={last / 'train_config.json'}", "--resume=true", "--steps=4",
    ])
    assert "loss_map" in log
    assert (out / "checkpoints" / "000004" / "pretrained_model" / "model.safetensors").exists()
    eval_dir = tmp_path / "eval"
    run([
        sys.executable, "-m", "lerobot.scripts.lerobot_eval", f"--policy.path={out / 'checkpoints' / 'last' / 'pretrained_model'}",
        "--env.type=highway", "--env.episode_length=2", "--eval.n_episodes=1", "--eval.batch_size=1", "--policy.device=cpu",
        f"--output_dir={eval_dir}",
    ])
    assert json.loads((eval_dir / "eval_info.json").read_text())["overall"]["n_episodes"] == 1
