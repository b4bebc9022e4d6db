"""Speed of MeanFuser on this machine, as ratios measured in one process (issue 4).

``python -m meanfuser_policy.model.benchmark [--checkpoint DIR] [--out reports/meanfuser_speed.json]``

- planning head (prior sample + MeanFlow head + selector, scene tokens given) at batch 1 and 64, with
  N = 1 (MeanFuser), 2, 5 and 10 head evaluations;
- end to end (encoder + planning head) at batch 1 and 64;
- one training step (forward + backward + AdamW) at batch 32 with ``torch.func.jvp``, with the official
  ``torch.autograd.functional.jvp``, and plain flow matching (r = t: no JVP).

Each figure is the median of repeated timings after warm-up; ratios are against the first row of
their group. Without ``--checkpoint`` the network is the CPU recipe's, with random weights and a prior
fitted on synthetic straight plans (speed does not depend on the weights).
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import time
from pathlib import Path

import torch

from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig
from meanfuser_policy.policy.modeling_meanfuser import MeanFuserPolicy

logger = logging.getLogger(__name__)
CPU_RECIPE = dict(encoder_ffn_dim=256, head_ffn_dim=512, arm_ffn_dim=256, arm_hidden_dim=256)
"""Widths of ``recipes/train_meanfuser.sh`` PROFILE=cpu."""


def median_seconds(fn, repeats: int, warmup: int = 3) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def synthetic_plans(n: int = 512) -> torch.Tensor:
    g = torch.Generator().manual_seed(0)
    s = torch.linspace(0.5, 4.0, 8)
    v = 5 + 25 * torch.rand(n, generator=g)
    y = torch.randint(-1, 2, (n,), generator=g).float() * 3.5
    return torch.stack([v[:, None] * s, y[:, None] * s / 4, torch.zeros(n, 8)], -1)


def make(checkpoint: Path | None, **overrides) -> MeanFuserPolicy:
    if checkpoint is not None:
        policy = MeanFuserPolicy.from_pretrained(str(checkpoint))
        for k, v in overrides.items():
            setattr(policy.config, k, v)
        policy.model.meanflow.config = policy.config.meanflow_config()  # the objective reads its own copy
        return policy
    policy = MeanFuserPolicy(MeanFuserConfig(device="cpu", **{**CPU_RECIPE, **overrides}))
    policy.model.fit_on_plans(synthetic_plans())
    return policy


def batch(b: int, frames: int = 1) -> dict:
    """A random preprocessed batch; with BEV history the images are ``(b, frames, 3, H, W)``."""
    image = torch.randn(b, 3, 128, 64) if frames == 1 else torch.randn(b, frames, 3, 128, 64)
    return {
        "observation.images.bev": image, "observation.state": torch.randn(b, 7),
        "action": synthetic_plans(b).reshape(b, 24), "observation.bev_semantic": torch.randint(0, 5, (b, 128, 64)),
    }


@torch.no_grad()
def inference_rows(policy: MeanFuserPolicy, repeats: int) -> list[dict]:
    model = policy.model.eval()
    rows = []
    for b in (1, 64):
        image, state = policy._inputs(batch(b, policy.config.bev_history_frames))
        enc = model.encode_scene(image, state)
        for steps in (1, 2, 5, 10):
            def head():
                proposals = model.sample_proposals(enc["scene_tokens"], steps)
                model.selector(proposals, enc["context"])
            rows.append({"group": f"planning head, batch {b}", "name": f"N = {steps}", "seconds": median_seconds(head, repeats)})
        rows.append({"group": f"end to end, batch {b}", "name": "N = 1", "seconds": median_seconds(
            lambda: model.plan(image, state), repeats)})
    return rows


def training_rows(checkpoint: Path | None, repeats: int) -> list[dict]:
    rows = []
    for name, overrides in (("torch.func.jvp", {"jvp_mode": "func"}), ("torch.autograd.functional.jvp", {"jvp_mode": "autograd"}),
                            ("flow matching (r = t)", {"prob_r_eq_t": 1.0})):
        torch.manual_seed(0)
        policy = make(checkpoint, **overrides)
        policy.train()
        data = batch(32, policy.config.bev_history_frames)
        opt = torch.optim.AdamW(policy.parameters(), lr=1e-4)

        def step():
            loss, _ = policy.forward(data)
            opt.zero_grad()
            loss.backward()
            opt.step()
        rows.append({"group": "training step, batch 32", "name": name, "seconds": median_seconds(step, repeats)})
    return rows


def with_ratios(rows: list[dict]) -> list[dict]:
    first = {}
    for r in rows:
        base = first.setdefault(r["group"], r["seconds"])
        r["ratio"] = r["seconds"] / base
    return rows


def markdown(rows: list[dict], meta: dict) -> str:
    lines = [f"Threads: {meta['threads']}; parameters: {meta['parameters']:,}; median of {meta['repeats']} timings.", "",
             "| measurement | variant | ms | ratio to the group's first row |", "|---|---|---|---|"]
    lines += [f"| {r['group']} | {r['name']} | {1000 * r['seconds']:.2f} | {r['ratio']:.2f} |" for r in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", type=Path, default=None)
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("outputs/meanfuser_speed.json"))
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    policy = make(args.checkpoint)
    rows = with_ratios(inference_rows(policy, args.repeats) + training_rows(args.checkpoint, max(5, args.repeats // 4)))
    meta = {"threads": args.threads, "parameters": sum(p.numel() for p in policy.parameters()), "repeats": args.repeats}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    args.out.with_suffix(".md").write_text(markdown(rows, meta))
    print(markdown(rows, meta))
    return {"meta": meta, "rows": rows}


if __name__ == "__main__":
    main()
