"""What each GMN component plans: driving style per component, measured on held-out scenes.

``python -m meanfuser_policy.model.gmn_report --checkpoint DIR --dataset data/demos_val --out reports/meanfuser``

For up to ``--frames`` frames of a (validation) dataset, the checkpoint plans K proposals, one per GMN
component in component order. Per component it reports the mean planned speed (4 s displacement / 4 s)
and the mean lateral end offset, with their spread over scenes, next to the component's k-means centre.
Writes ``gmn_components.json``, ``gmn_components.png`` (bars per component, centres in plan space) and
``gmn_proposals.png`` (BEV scenes with each component's proposal in its own colour).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from meanfuser_policy.envs.bev import BevSpec  # noqa: E402
from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, OBS_STATE  # noqa: E402
from meanfuser_policy.envs.tracker import planned_speed  # noqa: E402
from meanfuser_policy.policy.tensordict_module import PlannerActor  # noqa: E402


def component_styles(proposals: np.ndarray, centres: np.ndarray) -> list[dict]:
    """Per component: planned speed and lateral offset (mean, std over scenes) of ``proposals (N, K, 8, 3)``."""
    speed = planned_speed(proposals)
    lateral = proposals[:, :, -1, 1]
    return [
        {"component": k, "speed_mean": float(speed[:, k].mean()), "speed_std": float(speed[:, k].std()),
         "lateral_mean": float(lateral[:, k].mean()), "lateral_std": float(lateral[:, k].std()),
         "centre_speed": float(planned_speed(centres[k])), "centre_lateral": float(centres[k, -1, 1])}
        for k in range(proposals.shape[1])
    ]


def load_frames(root: Path, count: int, delta_indices: list[int] | None = None) -> list[dict]:
    """``count`` frames spread over the dataset; with ``delta_indices`` (the policy's
    ``observation_delta_indices``) each image is its BEV history ``(n, 3, H, W)``."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata

    deltas = None
    if delta_indices is not None:
        fps = LeRobotDatasetMetadata(f"local/{root.name}", root=root).fps
        deltas = {OBS_BEV: [i / fps for i in delta_indices]}
    ds = LeRobotDataset(f"local/{root.name}", root=root, delta_timestamps=deltas)
    picks = np.linspace(0, len(ds) - 1, min(count, len(ds))).astype(int)
    return [ds[int(i)] for i in picks]


def frames_batch(actor: PlannerActor, frames: list[dict]) -> dict:
    """Dataset frames as one batch through the actor's preprocessor, as its policy's ``plan`` takes it."""
    return actor.preprocessor({OBS_BEV: torch.stack([f[OBS_BEV] for f in frames]), OBS_STATE: torch.stack([f[OBS_STATE] for f in frames])})


def plan_frames(actor: PlannerActor, frames: list[dict]) -> np.ndarray:
    """Proposals ``(F, K, 8, 3)`` of the actor's policy for dataset frames (their own history, if any)."""
    return actor.policy.plan(frames_batch(actor, frames))["proposals"].numpy()


def current_image(frame: dict) -> np.ndarray:
    """The frame's current BEV image ``(H, W, 3)`` (the last of its history)."""
    image = frame[OBS_BEV]
    return (image[-1] if image.ndim == 4 else image).permute(1, 2, 0).numpy()


def save_component_plot(styles: list[dict], centres: np.ndarray, path: Path) -> None:
    order = sorted(range(len(styles)), key=lambda k: styles[k]["centre_speed"])
    colors = plt.cm.viridis(np.linspace(0, 1, len(styles)))
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(12, 3.6))
    x = np.arange(len(order))
    a.bar(x, [styles[k]["speed_mean"] for k in order], yerr=[styles[k]["speed_std"] for k in order], color=colors, capsize=3)
    a.plot(x, [styles[k]["centre_speed"] for k in order], "kx", label="k-means centre")
    a.set_xticks(x, [str(k) for k in order])
    a.set_xlabel("GMN component (sorted by centre speed)")
    a.set_ylabel("planned speed over 4 s [m/s]")
    a.legend(fontsize=7)
    b.bar(x, [styles[k]["lateral_mean"] for k in order], yerr=[styles[k]["lateral_std"] for k in order], color=colors, capsize=3)
    b.plot(x, [styles[k]["centre_lateral"] for k in order], "kx")
    b.set_xticks(x, [str(k) for k in order])
    b.set_xlabel("GMN component")
    b.set_ylabel("lateral offset at 4 s [m] (left +)")
    for i, k in enumerate(order):
        c.plot(-centres[k, :, 1], centres[k, :, 0], "-o", ms=2, color=colors[i], label=str(k))
    c.set_xlabel("lateral [m] (right +)")
    c.set_ylabel("forward [m]")
    c.set_title("k-means centres", fontsize=9)
    c.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def save_proposal_scenes(frames: list[dict], proposals: np.ndarray, styles: list[dict], path: Path, count: int = 6) -> None:
    spec = BevSpec()
    order = sorted(range(len(styles)), key=lambda k: styles[k]["centre_speed"])
    colors = plt.cm.viridis(np.linspace(0, 1, len(styles)))
    picks = np.linspace(0, len(frames) - 1, min(count, len(frames))).astype(int)
    fig, axes = plt.subplots(1, len(picks), figsize=(1.9 * len(picks), 3.8), squeeze=False)
    for ax, i in zip(axes[0], picks):
        ax.imshow(current_image(frames[i]))
        for rank, k in enumerate(order):
            px = spec.ego_to_pixels(np.concatenate([np.zeros((1, 2)), proposals[i, k, :, :2]]))
            ax.plot(px[:, 0], px[:, 1], "-", color=colors[rank], lw=1.2)
        ax.set_xlim(-0.5, spec.width_px - 0.5)
        ax.set_ylim(spec.height_px - 0.5, -0.5)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{frames[i]['task']}", fontsize=8)
    fig.suptitle("one proposal per GMN component: dark = slowest centre, yellow = fastest", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", type=Path, required=True)
    p.add_argument("--dataset", type=Path, default=Path("data/demos_val"))
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--out", type=Path, default=Path("reports/meanfuser"))
    args = p.parse_args(argv)
    torch.manual_seed(0)
    actor = PlannerActor.from_pretrained(args.checkpoint)
    frames = load_frames(args.dataset, args.frames, actor.policy.config.observation_delta_indices)
    proposals = plan_frames(actor, frames)
    centres = actor.policy.model.prior.centres.numpy() if hasattr(actor.policy.model.prior, "centres") else proposals.mean(0)
    styles = component_styles(proposals, centres)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "gmn_components.json").write_text(json.dumps({"frames": len(frames), "dataset": str(args.dataset), "components": styles}, indent=2))
    save_component_plot(styles, centres, args.out / "gmn_components.png")
    save_proposal_scenes(frames, proposals, styles, args.out / "gmn_proposals.png")
    for s in styles:
        print(f"component {s['component']}: speed {s['speed_mean']:.1f} +- {s['speed_std']:.1f} m/s (centre {s['centre_speed']:.1f}), "
              f"lateral {s['lateral_mean']:+.2f} m (centre {s['centre_lateral']:+.2f})")
    return styles


if __name__ == "__main__":
    main()
