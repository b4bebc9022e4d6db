"""Expert report: crash rate, off-road rate and mean speed per expert and scenario.

``python -m meanfuser_policy.experts.report --episodes 50 --out reports/experts.md``

Episodes use the *test* seed range (datasets/README.md) and the clean executed plan (no perturbation).
Each finished episode is appended to ``<out>.jsonl`` at once and skipped on a rerun, so an interrupted
run resumes where it stopped. Rates come with 95 % Wilson intervals.
"""

from __future__ import annotations

import argparse
import json
import logging
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from meanfuser_policy.data.episodes import episode_rng
from meanfuser_policy.data.splits import split_seeds
from meanfuser_policy.envs.plan_tracking_env import PlanTrackingEnv
from meanfuser_policy.experts.demonstrator import Demonstrator, sample_style
from meanfuser_policy.experts.reference_planner import ReferencePlanner

logger = logging.getLogger(__name__)

EXPERTS = ("demonstrator", "reference")


def make_expert(name: str, scenario: str, seed: int):
    if name == "demonstrator":
        return Demonstrator(sample_style(episode_rng(scenario, seed)))
    if name == "reference":
        return ReferencePlanner()
    raise ValueError(f"expert: got {name!r}, expected one of {EXPERTS}")


def run_episode(job: tuple[str, str, int]) -> dict:
    """Drive one episode with an expert; returns its outcome."""
    expert_name, scenario, seed = job
    env = PlanTrackingEnv(scenario=scenario)
    env.reset(seed=seed)
    expert = make_expert(expert_name, scenario, seed)
    expert.reset(env)
    speeds, steps, start = [], 0, time.perf_counter()
    while True:
        _, _, terminated, truncated, info = env.step(expert.plan(env))
        steps += 1
        speeds.extend(info["ego_speed"][info["substeps_valid"]].tolist())
        if terminated or truncated:
            break
    return {
        "expert": expert_name, "scenario": scenario, "seed": seed, "steps": steps, "time": info["time"],
        "crashed": bool(info["crashed"]), "off_road": bool(info["off_road"]), "mean_speed": float(np.mean(speeds)),
        "distance": float(info["distance_travelled"][-1]), "seconds_per_step": (time.perf_counter() - start) / steps,
    }


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarize(rows: list[dict]) -> list[dict]:
    out = []
    keys = sorted({(r["expert"], r["scenario"]) for r in rows}, key=lambda k: (EXPERTS.index(k[0]), k[1]))
    for expert, scenario in keys:
        group = [r for r in rows if r["expert"] == expert and r["scenario"] == scenario]
        n = len(group)
        crashes = sum(r["crashed"] for r in group)
        off = sum(r["off_road"] for r in group)
        out.append({
            "expert": expert, "scenario": scenario, "episodes": n,
            "crash_rate": crashes / n, "crash_ci": wilson_interval(crashes, n),
            "off_road_rate": off / n, "off_road_ci": wilson_interval(off, n),
            "mean_speed": float(np.mean([r["mean_speed"] for r in group])),
            "mean_duration": float(np.mean([r["time"] for r in group])),
            "ms_per_step": 1000 * float(np.mean([r["seconds_per_step"] for r in group])),
        })
    return out


def markdown_table(summary: list[dict]) -> str:
    lines = [
        "| expert | scenario | episodes | crash rate [95 % CI] | off-road rate [95 % CI] | mean speed [m/s] | mean episode length [s] | planning cost [ms/step] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        lines.append(
            f"| {s['expert']} | {s['scenario']} | {s['episodes']} | {100 * s['crash_rate']:.1f} % [{100 * s['crash_ci'][0]:.1f}, {100 * s['crash_ci'][1]:.1f}] "
            f"| {100 * s['off_road_rate']:.1f} % [{100 * s['off_road_ci'][0]:.1f}, {100 * s['off_road_ci'][1]:.1f}] "
            f"| {s['mean_speed']:.1f} | {s['mean_duration']:.1f} | {s['ms_per_step']:.0f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--experts", nargs="+", default=list(EXPERTS))
    p.add_argument("--scenarios", nargs="+", default=["highway", "merge", "roundabout", "intersection"])
    p.add_argument("--skip", nargs="*", default=[], help="expert:scenario cells to leave out, e.g. reference:intersection (the slowest)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", type=Path, default=Path("reports/experts_table.md"))
    args = p.parse_args(argv)
    results_path = args.out.with_suffix(".jsonl")
    results_path.parent.mkdir(parents=True, exist_ok=True)
    rows = [json.loads(line) for line in results_path.read_text().splitlines()] if results_path.exists() else []
    done = {(r["expert"], r["scenario"], r["seed"]) for r in rows}
    jobs = [
        (e, s, seed)
        for e in args.experts for s in args.scenarios if f"{e}:{s}" not in args.skip
        for seed in split_seeds("test", 0, args.episodes) if (e, s, seed) not in done
    ]
    logger.info("%d episodes to run, %d already in %s", len(jobs), len(done), results_path)
    pool = mp.get_context("spawn").Pool(args.workers) if args.workers > 1 else None
    results = pool.imap_unordered(run_episode, jobs) if pool else map(run_episode, jobs)
    with results_path.open("a") as f:
        for row in tqdm(results, total=len(jobs), desc="expert episodes"):
            f.write(json.dumps(row) + "\n")
            f.flush()
            rows.append(row)
    if pool:
        pool.close()
    args.out.write_text(markdown_table(summarize(rows)) + "\n")
    print(markdown_table(summarize(rows)))


if __name__ == "__main__":
    main()
