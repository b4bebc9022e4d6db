"""Does the selector read its proposals? How far the final plan moves when the proposals are swapped.

``python -m meanfuser_policy.eval.selector_sensitivity --policy CHECKPOINT [CHECKPOINT ...]`` plans
held-out dataset frames (``data/demos_val``, never the test seeds) with a MeanFuser-family checkpoint
(GMN or Gaussian prior, MeanFlow or flow-matching head, any selector), then runs the selector again on
the same scene context with the proposals replaced:

- ``other_scene``: each frame gets the proposals of the next frame in the list (frames are spread over
  the dataset, so these are another scene's plans);
- ``all_first``: every proposal is replaced by the frame's first proposal (one mode only);
- ``steps<N>`` (with ``--steps N``): the proposals come from the same noise through N sampler steps
  instead of the configured number (how much more steps change the proposals, and the plan).

It reports how far the proposals moved and how far the final plan moved (mean pose distance over the
8 poses, metres). The averaging selector (M3) moves with its proposals by construction; a selector
whose plan stays put while its proposals move by metres has learned to plan from the scene context
alone, whatever its attention weights say. ``plan_error`` and ``best_proposal_error`` (the nearest
proposal's distance to the demonstrator's plan) tell whether reading the proposals could have helped.
Rows are appended to ``--out`` (one JSON line per checkpoint, replacing an earlier row of the same one).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import torch
from torch import Tensor

from meanfuser_policy.eval.jsonl_rows import write_rows

log = logging.getLogger(__name__)


def pose_distance(a: Tensor, b: Tensor) -> Tensor:
    """Mean distance between the 8 poses' positions of plans ``(..., 8, 3)`` [m]."""
    return (a[..., :2] - b[..., :2]).norm(dim=-1).mean(-1)


@torch.no_grad()
def selector_sensitivity(
    policy, batch: dict[str, Tensor], target: Tensor | None = None, steps: int | None = None, seed: int = 0
) -> dict[str, float]:
    """Plan a preprocessed ``batch`` of at least 2 frames, then re-run the selector on swapped proposals.

    Args:
        policy: a MeanFuser-family LeRobot policy (its model has ``encode_scene``, ``sample_proposals``,
            ``selector`` and ``codec``).
        batch: a preprocessed batch, as the policy's ``plan`` takes it.
        target: the demonstrator's plans ``(B, 8, 3)``, for the two error columns (optional).
        steps: also sample the proposals from the same noise with this many sampler steps.
        seed: the prior's noise.
    """
    model = policy.model
    for name in ("encode_scene", "sample_proposals", "selector", "codec"):
        if not hasattr(model, name):
            raise TypeError(f"policy: {type(policy).__name__} has no {name!r}; expected a MeanFuser-family policy "
                            "(prior -> head -> selector over K proposals)")
    enc = model.encode_scene(*policy._inputs(batch))
    if enc["context"].shape[0] < 2:
        raise ValueError(f"batch: {enc['context'].shape[0]} frame; expected at least 2 (other_scene swaps proposals between frames)")
    proposals = model.sample_proposals(enc["scene_tokens"], generator=torch.Generator().manual_seed(seed))
    plan = model.codec.decode(model.selector(proposals, enc["context"])[0])
    decoded = model.codec.decode(proposals)
    row: dict[str, float] = {"frames": int(proposals.shape[0]), "proposals": int(proposals.shape[1]),
                             "sampler_steps": int(model.config.num_inference_steps)}
    swaps = {"other_scene": proposals.roll(1, dims=0), "all_first": proposals[:, :1].expand_as(proposals).contiguous()}
    if steps is not None:
        swaps[f"steps{steps}"] = model.sample_proposals(enc["scene_tokens"], steps, torch.Generator().manual_seed(seed))
    for name, swapped in swaps.items():
        moved = model.codec.decode(model.selector(swapped, enc["context"])[0])
        row[f"{name}_proposal_move"] = float(pose_distance(model.codec.decode(swapped), decoded).mean())
        row[f"{name}_plan_move"] = float(pose_distance(moved, plan).mean())
    if target is not None:
        target = target.reshape(-1, *plan.shape[1:]).to(plan.dtype)
        row["plan_error"] = float(pose_distance(plan, target).mean())
        row["best_proposal_error"] = float(pose_distance(decoded, target[:, None]).min(1).values.mean())
    return row


def checkpoint_row(checkpoint: Path, dataset: Path, frames: int, steps: int | None = None) -> dict:
    """One checkpoint's row on ``frames`` frames spread over ``dataset``."""
    from meanfuser_policy.model.gmn_report import frames_batch, load_frames
    from meanfuser_policy.policy.tensordict_module import PlannerActor

    actor = PlannerActor.from_pretrained(checkpoint)
    picked = load_frames(dataset, frames, actor.policy.config.observation_delta_indices)
    row = selector_sensitivity(actor.policy, frames_batch(actor, picked), torch.stack([f["action"] for f in picked]), steps)
    return {"checkpoint": str(checkpoint), "dataset": str(dataset), "selector": actor.policy.config.selector, **row}


def main(argv: list[str] | None = None) -> list[dict]:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", type=Path, nargs="+", required=True, help="checkpoint directories (pretrained_model)")
    p.add_argument("--dataset", type=Path, default=Path("data/demos_val"))
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--steps", type=int, default=None, help="also compare proposals sampled with this many steps")
    p.add_argument("--out", type=Path, default=Path("reports/benchmark/selector_sensitivity.jsonl"))
    args = p.parse_args(argv)
    rows = []
    for checkpoint in args.policy:
        row = checkpoint_row(checkpoint, args.dataset, args.frames, args.steps)
        rows.append(row)
        print(f"{checkpoint} ({row['selector']}): another scene's proposals move the proposals "
              f"{row['other_scene_proposal_move']:.2f} m and the plan {row['other_scene_plan_move']:.3f} m; "
              f"one mode only: {row['all_first_proposal_move']:.2f} m / {row['all_first_plan_move']:.3f} m; "
              f"plan error {row['plan_error']:.2f} m, best proposal {row['best_proposal_error']:.2f} m"
              + (f"; {args.steps} sampler steps: {row[f'steps{args.steps}_proposal_move']:.2f} m / "
                 f"{row[f'steps{args.steps}_plan_move']:.3f} m" if args.steps else ""))
    write_rows(rows, args.out)
    log.info("wrote %s", args.out)
    return rows


if __name__ == "__main__":
    main()
