"""The README main job: record a small demonstration dataset and picture some of its scenes.

``python -m meanfuser_policy.demo --out outputs/demo`` records a few highway and merge episodes into
``<out>/dataset`` (a LeRobotDataset v3.0), reads them back through ``LeRobotDataset`` and writes
``<out>/scenes.png``: BEV image and semantic label of several frames with the expert plan drawn on them.
Later issues extend this job with training and closed-loop evaluation.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

import numpy as np

from meanfuser_policy.data.record import record
from meanfuser_policy.envs.bev import BevSpec
from meanfuser_policy.visualize import save_scene_grid

logger = logging.getLogger(__name__)


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("outputs/demo"))
    p.add_argument("--episodes", type=int, default=4, help="episodes per scenario")
    p.add_argument("--duration", type=float, default=15.0, help="episode time limit [s]")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)

    root = args.out / "dataset"
    summary = record(
        root, f"local/{args.out.name}", ["highway", "merge"], episodes=args.episodes, workers=args.workers,
        overwrite=True, env_config={"duration": args.duration},
    )
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(f"local/{args.out.name}", root=root)
    picks = np.linspace(0, len(ds) - 1, 6).astype(int)
    frames = []
    for i in picks:
        item = ds[int(i)]
        frames.append({
            "image": (item["observation.images.bev"].permute(1, 2, 0).numpy() * 255).astype(np.uint8),
            "label": item["observation.bev_semantic"].numpy(),
            "plan": item["action"].reshape(8, 3).numpy(),
            "title": f"{item['task']} ep {int(item['episode_index'])} t={float(item['timestamp']):.1f}s",
        })
    picture = save_scene_grid(frames, BevSpec(), args.out / "scenes.png")
    print(f"dataset: {root} ({ds.num_episodes} episodes, {len(ds)} frames, {summary['frames_per_second']:.1f} frames/s)")
    print(f"picture: {picture}")


if __name__ == "__main__":
    main()
