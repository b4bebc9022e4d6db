"""How much a planner's consecutive plans differ: the check behind a low EC (extended comfort) score.

``python -m meanfuser_policy.eval.plan_consistency --policy CHECKPOINT [--scenario highway] [--episodes 3]``
drives validation episodes (never the test seeds) and prints, per episode, how often the most weighted
proposal changes from one 0.5 s step to the next and how much the chosen plan's planned speed
(``envs.tracker.planned_speed``) changes; ``--out FILE`` also keeps the rows (JSON lines, one per policy,
scenario and seed; a rerun replaces its own rows), as the benchmark does in
``reports/benchmark/plan_consistency.jsonl``.
A selector that hops between proposals of different speeds shows both; EC only says that the plans
disagree, not why.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

import numpy as np
from tqdm import tqdm

from meanfuser_policy import registry
from meanfuser_policy.data.splits import split_seeds
from meanfuser_policy.envs.tracker import planned_speed
from meanfuser_policy.eval.jsonl_rows import write_rows
from meanfuser_policy.eval.policies import ACTION, seeded_noise
from meanfuser_policy.eval.torchrl_env import make_env
from meanfuser_policy.policy.tensordict_module import WEIGHTS

ROW_KEY = ("policy", "scenario", "seed")


def episode_consistency(policy, scenario: str, seed: int, max_steps: int = 200) -> dict:
    """One episode: steps, how often the most weighted proposal changed, the mean change of plan speed.

    A stochastic policy's noise is seeded from the episode (:func:`~meanfuser_policy.eval.policies.seeded_noise`),
    as in :mod:`meanfuser_policy.eval.run`, so a rerun drives the same episode."""
    env = make_env(scenario, num_workers=1, episode_seeds=[seed], privileged=False, demonstrator=False)
    picks, speeds = [], []
    try:
        with seeded_noise(seed):
            td = env.reset()
            for _ in range(max_steps):
                td = policy(td)
                weights = td.get(WEIGHTS, None)
                if weights is not None:
                    picks.append(int(weights.reshape(-1, weights.shape[-1])[0].argmax()))
                speeds.append(float(planned_speed(td.get(ACTION).reshape(-1, 8, 3)[0])))
                td = env.step(td)
                if bool(td["next", "done"].reshape(-1)[0]):
                    break
                td = td["next"]
    finally:
        env.close()
    return {
        "seed": seed, "steps": len(speeds),
        "pick_changes": sum(a != b for a, b in zip(picks, picks[1:])) if picks else None,
        "mean_speed_change": float(np.abs(np.diff(speeds)).mean()) if len(speeds) > 1 else 0.0,
    }


def main(argv: list[str] | None = None) -> list[dict]:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", required=True, help="a registry name or a checkpoint path")
    p.add_argument("--scenario", default="highway")
    p.add_argument("--episodes", type=int, default=3, help="the first validation seeds")
    p.add_argument("--out", type=Path, default=None, help="JSON-lines file to keep the rows in")
    args = p.parse_args(argv)
    policy = registry.make_policy(args.policy)
    rows = [{"policy": args.policy, "scenario": args.scenario, **episode_consistency(policy, args.scenario, seed)}
            for seed in tqdm(split_seeds("val", 0, args.episodes), desc=f"{args.policy} / {args.scenario}", unit="ep")]
    if args.out is not None:
        write_rows(rows, args.out, key=ROW_KEY)
    for r in rows:
        changes = "-" if r["pick_changes"] is None else f"{r['pick_changes']} of {r['steps'] - 1} steps"
        print(f"{args.policy} {args.scenario} seed {r['seed']}: {r['steps']} steps, most weighted proposal changed in "
              f"{changes}, mean change of plan speed {r['mean_speed_change']:.2f} m/s")
    return rows


if __name__ == "__main__":
    main()
