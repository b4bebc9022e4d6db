"""The README main job: record demonstrations, train MeanFuser with lerobot-train, drive it closed loop.

``python -m meanfuser_policy.demo --out outputs/demo`` (6.5 minutes measured on 2 CPU cores):

1. records highway and merge demonstrations into ``<out>/dataset`` (a LeRobotDataset v3.0, train seeds)
   and pictures some frames in ``<out>/scenes.png``;
2. trains MeanFuser on them with the real ``lerobot-train`` CLI into ``<out>/train``;
3. evaluates the last checkpoint closed loop on held-out test seeds with the TorchRL evaluation command
   into ``<out>/eval`` and prints the metric table and the pictures' paths.

``--quick`` shrinks every stage (1.5 minutes measured): a smoke run, not a driver. ``--pretrained`` skips
recording and training and evaluates the checkpoint shipped in the package (registry name
``meanfuser``). A short training run drives far worse than the shipped checkpoint; the recipe that
trains that one is ``recipes/train_meanfuser.sh``.
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from meanfuser_policy.data.record import record
from meanfuser_policy.envs.bev import BevSpec
from meanfuser_policy.visualize import save_scene_grid

logger = logging.getLogger(__name__)

SIZES = {
    # episodes per scenario, episode length [s], training steps, batch, evaluation episodes per scenario
    "full": {"episodes": 12, "duration": 20.0, "steps": 600, "batch": 32, "eval_episodes": 10},
    "quick": {"episodes": 2, "duration": 10.0, "steps": 40, "batch": 16, "eval_episodes": 2},
}
CPU_WIDTHS = ["--policy.encoder_ffn_dim=256", "--policy.head_ffn_dim=512", "--policy.arm_ffn_dim=256", "--policy.arm_hidden_dim=256"]


def picture_dataset(root: Path, out: Path) -> Path:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(f"local/{root.name}", root=root)
    frames = []
    for i in np.linspace(0, len(ds) - 1, 6).astype(int):
        item = ds[int(i)]
        frames.append({
            "image": (item["observation.images.bev"].permute(1, 2, 0).numpy() * 255).astype(np.uint8),
            "label": item["observation.bev_semantic"].numpy(),
            "plan": item["action"].reshape(8, 3).numpy(),
            "title": f"{item['task']} ep {int(item['episode_index'])} t={float(item['timestamp']):.1f}s",
        })
    return save_scene_grid(frames, BevSpec(), out / "scenes.png")


def train(dataset: Path, out: Path, steps: int, batch: int) -> Path:
    """Run ``lerobot-train`` (the real CLI) and return the last checkpoint."""
    if out.exists():
        shutil.rmtree(out)  # a fresh run: lerobot-train refuses an existing output directory
    cmd = [
        sys.executable, "-m", "lerobot.scripts.lerobot_train", "--policy.type=meanfuser", f"--dataset.repo_id=local/{dataset.name}",
        f"--dataset.root={dataset}", "--policy.push_to_hub=false", "--policy.device=cpu", f"--steps={steps}", f"--batch_size={batch}",
        f"--policy.scheduler_decay_steps={steps}", "--policy.scheduler_warmup_steps=20", f"--save_freq={steps}", "--log_freq=20",
        "--num_workers=1", "--wandb.enable=false", f"--output_dir={out}", *CPU_WIDTHS,
    ]
    logger.info("training: %s", " ".join(cmd[2:]))
    subprocess.run(cmd, check=True)
    return out / "checkpoints" / "last" / "pretrained_model"


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("outputs/demo"))
    p.add_argument("--quick", action="store_true", help="a 3-minute smoke run of every stage")
    p.add_argument("--pretrained", action="store_true", help="evaluate the shipped checkpoint instead of training one")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    size = SIZES["quick" if args.quick else "full"]

    pictures = []
    if args.pretrained:
        policy = "meanfuser"
    else:
        root = args.out / "dataset"
        summary = record(
            root, f"local/{root.name}", ["highway", "merge"], episodes=size["episodes"], workers=args.workers,
            overwrite=True, env_config={"duration": size["duration"]},
        )
        pictures.append(picture_dataset(root, args.out))
        print(f"dataset: {root} ({summary['frames']} frames, {summary['frames_per_second']:.1f} frames/s)")
        policy = str(train(root, args.out / "train", size["steps"], size["batch"]))

    from meanfuser_policy.eval import run

    eval_out = args.out / "eval"
    if eval_out.exists():  # the evaluation resumes by seed: a new checkpoint must not inherit old rows
        shutil.rmtree(eval_out)
    eval_args = ["--policy", policy, "--episodes", str(size["eval_episodes"]), "--workers", str(args.workers), "--out", str(eval_out)]
    if args.quick:
        eval_args += ["--scenarios", "highway", "--duration", "6"]
    run.main(eval_args)
    pictures += sorted(eval_out.glob("*_snapshots.png")) + sorted(eval_out.glob("*_rollout.gif"))
    print("pictures:\n" + "\n".join(f"  {p}" for p in pictures))


if __name__ == "__main__":
    main()
