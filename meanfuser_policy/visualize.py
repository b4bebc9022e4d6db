"""Pictures of recorded scenes: BEV image and semantic label with the expert plan drawn on them."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from meanfuser_policy.envs.bev import SEMANTIC_CLASSES, BevSpec  # noqa: E402

SEMANTIC_COLORS = ["#1b1b1b", "#6b6b6b", "#f2f2f2", "#4aa3df", "#3ecf5a"]


def plot_scene(ax_image, ax_label, image: np.ndarray, label: np.ndarray, plan: np.ndarray, spec: BevSpec, title: str) -> None:
    """Draw one frame: ``image (H, W, 3)``, ``label (H, W)`` and the ``(8, 3)`` ego-frame plan on both."""
    px = spec.ego_to_pixels(np.concatenate([np.zeros((1, 2)), plan[:, :2]], axis=0))
    ax_image.imshow(image)
    ax_label.imshow(label, cmap=ListedColormap(SEMANTIC_COLORS), vmin=0, vmax=len(SEMANTIC_CLASSES) - 1, interpolation="nearest")
    for ax in (ax_image, ax_label):
        ax.plot(px[:, 0], px[:, 1], "-o", color="#ff3b30", ms=2.5, lw=1.2)
        ax.set_xlim(-0.5, spec.width_px - 0.5)
        ax.set_ylim(spec.height_px - 0.5, -0.5)  # a plan beyond the view is clipped, not zoomed out
        ax.set_xticks([])
        ax.set_yticks([])
    ax_image.set_title(title, fontsize=8)


def save_scene_grid(frames: list[dict], spec: BevSpec, path: Path) -> Path:
    """Save a grid of frames, each ``{"image", "label", "plan", "title"}``, as a PNG."""
    n = len(frames)
    fig, axes = plt.subplots(2, n, figsize=(1.9 * n, 6.4), squeeze=False)
    for i, f in enumerate(frames):
        plot_scene(axes[0, i], axes[1, i], f["image"], f["label"], f["plan"], spec, f["title"])
    axes[1, 0].set_ylabel("semantic label", fontsize=8)
    axes[0, 0].set_ylabel("BEV image", fontsize=8)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in SEMANTIC_COLORS] + [plt.Line2D([], [], color="#ff3b30", marker="o")]
    fig.legend(handles, [*SEMANTIC_CLASSES, "expert plan (4 s)"], loc="lower center", ncol=6, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _draw_frame(frame: dict, spec: BevSpec, scale: int = 4):
    """PIL image of a BEV frame, upscaled, with the proposals (thin) and the chosen plan (thick) drawn."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame["image"]).resize((spec.width_px * scale, spec.height_px * scale), Image.NEAREST)
    draw = ImageDraw.Draw(image)

    def line(plan: np.ndarray, color: tuple, width: int) -> None:
        px = spec.ego_to_pixels(np.concatenate([np.zeros((1, 2)), plan[:, :2]], axis=0)) * scale
        draw.line([tuple(p) for p in px], fill=color, width=width)

    for proposal in frame.get("proposals") if frame.get("proposals") is not None else []:
        line(proposal, (255, 200, 0), 1)
    line(frame["plan"], (255, 59, 48), 3)
    return image


def save_plan_snapshots(frames: list[dict], spec: BevSpec, path: Path, title: str, count: int = 6) -> Path:
    """A row of BEV frames of one rollout with the chosen plan (red) and the proposals (yellow)."""
    picks = np.linspace(0, len(frames) - 1, min(count, len(frames))).astype(int)
    fig, axes = plt.subplots(1, len(picks), figsize=(1.9 * len(picks), 3.6), squeeze=False)
    for ax, i in zip(axes[0], picks):
        ax.imshow(_draw_frame(frames[i], spec))
        ax.set_title(f"t = {0.5 * i:.1f} s", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def save_plan_gif(frames: list[dict], spec: BevSpec, path: Path) -> Path:
    """An animation of one rollout (2 frames per second of driving, played at 4 fps)."""
    images = [_draw_frame(f, spec) for f in frames]
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=250, loop=0)
    return path
