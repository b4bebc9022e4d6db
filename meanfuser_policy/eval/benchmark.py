"""Evaluation speed: env steps per second through the collector, and where the time goes.

``python -m meanfuser_policy.eval.benchmark --steps 60`` measures, in one process and on the same seeds:

1. steps per second of a TorchRL ``Collector`` driving the constant-velocity policy on highway with 1
   and 2 workers, with and without the privileged expert plans (the evaluation needs them for EP);
2. the share of a single-process evaluation step spent in simulation (highway-env steps), rendering
   (both BEV views), the privileged experts, the policy, and the metrics (scored after the episode).

It prints markdown tables for the report.
"""

from __future__ import annotations

import argparse
import cProfile
import logging
import pstats
import time

from torchrl.collectors import Collector

from meanfuser_policy.eval.episode_metrics import EpisodeTrajectory, episode_metrics
from meanfuser_policy.eval.policies import constant_velocity_policy
from meanfuser_policy.eval.privileged import REFERENCE_PROGRESS
from meanfuser_policy.eval.torchrl_env import INFO_KEYS, make_env

SHARE_FUNCTIONS = {
    "simulation": ("abstract.py", "step"),
    "rendering": [("bev.py", "render_bev_image"), ("bev.py", "rasterize_bev_semantics")],
    "privileged experts": ("privileged.py", "_add"),
    "policy": ("policies.py", "forward"),
    "metrics": ("episode_metrics.py", "episode_metrics"),
}


def collector_rate(workers: int, privileged: bool, steps: int) -> float:
    env = make_env("highway", {"duration": 1000.0}, num_workers=workers, privileged=privileged, demonstrator=False, episode_seeds=list(range(2_000_000, 2_000_000 + 4 * workers)))
    collector = Collector(env, constant_velocity_policy(), frames_per_batch=workers * 4, total_frames=-1)
    it = iter(collector)
    next(it)  # start-up (worker processes, first resets) is not measured
    start, done = time.perf_counter(), 0
    while done < steps:
        done += next(it).numel()
    rate = done / (time.perf_counter() - start)
    collector.shutdown()
    return rate


def time_shares(steps: int) -> dict[str, float]:
    env = make_env("highway", {"duration": steps * 0.5}, episode_seeds=[2_000_000], demonstrator=False)
    policy = constant_velocity_policy()

    def run() -> None:
        td = env.reset()
        traj = EpisodeTrajectory()
        traj.add({k: td[k].numpy() for k in INFO_KEYS}, is_reset=True)
        progress = []
        for _ in range(steps):
            td = policy(td)
            progress.append(float(td[REFERENCE_PROGRESS][0]))
            td = env.step(td)
            traj.add({k: td["next", k].numpy() for k in INFO_KEYS})
            td = td["next"]
            if td["done"].any():
                break
        episode_metrics(traj, progress, steps * 0.5)

    profile = cProfile.Profile()
    profile.enable()
    run()
    profile.disable()
    stats = pstats.Stats(profile).stats
    total = max(t for (_, _, _), (_, _, _, t, _) in stats.items())
    shares = {}
    for name, targets in SHARE_FUNCTIONS.items():
        targets = targets if isinstance(targets, list) else [targets]
        shares[name] = sum(
            ct for (file, _, func), (_, _, _, ct, _) in stats.items() if any(file.endswith(f) and func == fn for f, fn in targets)
        ) / total
    return shares


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.WARNING)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=60)
    args = p.parse_args(argv)
    print("| workers | privileged plans | env steps / s |\n|---|---|---|")
    for privileged in (False, True):
        for workers in (1, 2):
            print(f"| {workers} | {'yes' if privileged else 'no'} | {collector_rate(workers, privileged, args.steps):.1f} |")
    print("\n| part | share of an evaluation step |\n|---|---|")
    for name, share in time_shares(args.steps).items():
        print(f"| {name} | {100 * share:.0f} % |")


if __name__ == "__main__":
    main()
