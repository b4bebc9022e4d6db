"""Closed-loop evaluation in TorchRL collectors: ``python -m meanfuser_policy.eval.run --policy reference``.

For each scenario the held-out test seeds (``datasets/README.md``) are dealt to ``--workers`` envs of a
``ParallelEnv`` and driven by a TorchRL ``Collector``. Every finished episode is scored
(:mod:`meanfuser_policy.eval.episode_metrics`) and appended to ``<out>/<scenario>.jsonl`` at once, so an
interrupted run keeps its episodes and a rerun skips them. A stochastic policy's noise is seeded from the
first episode to run, so the same run gives the same rows. At the end ``<out>/summary.json`` (means with
95 % intervals), ``<out>/summary.md`` and pictures (``<out>/<scenario>_snapshots.png``: BEV frames with the
chosen plan and the proposals; ``<out>/<scenario>_rollout.gif``) are written.
"""

from __future__ import annotations

import argparse
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import Collector
from tqdm import tqdm

from meanfuser_policy import registry
from meanfuser_policy.data.splits import split_seeds
from meanfuser_policy.envs.frames import ego_to_map_poses
from meanfuser_policy.envs.bev import BevSpec
from meanfuser_policy.envs.plan_tracking_env import LABEL_SEMANTIC, OBS_BEV, SCENARIO_DURATIONS
from meanfuser_policy.eval.episode_metrics import EpisodeTrajectory, episode_metrics
from meanfuser_policy.eval.policies import ACTION, PROPOSALS, seeded_noise, validate_policy_output
from meanfuser_policy.eval.privileged import DEMONSTRATOR_PLAN, REFERENCE_PROGRESS
from meanfuser_policy.eval.proposal_metrics import diversity, min_l2, proposals_off_road
from meanfuser_policy.eval.summary import summarize, write_summary
from meanfuser_policy.eval.torchrl_env import INFO_KEYS, make_env

logger = logging.getLogger(__name__)

SPARE_SEEDS = 2
"""Extra seeds per worker, never scored: a worker done with its own seeds keeps driving the last of them
while the others finish (ParallelEnv workers step together)."""
SNAPSHOT_EPISODES = 1
"""Episodes per scenario whose frames are kept for the pictures."""
BEV_SPEC = BevSpec()
"""The evaluation runs the env's default BEV grid."""


class CheckedPolicy(TensorDictModuleBase):
    """Runs a policy and refuses malformed plans (:func:`validate_policy_output`) before the env sees them."""

    def __init__(self, policy: TensorDictModuleBase) -> None:
        super().__init__()
        self.policy = policy
        self.in_keys = list(policy.in_keys)
        self.out_keys = list(policy.out_keys)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        td = self.policy(td)
        validate_policy_output(td)
        return td


@dataclass
class _Episode:
    seed: int
    traj: EpisodeTrajectory = field(default_factory=EpisodeTrajectory)
    plans_map: list = field(default_factory=list)
    reference_progress: list = field(default_factory=list)
    diversity: list = field(default_factory=list)
    min_l2: list = field(default_factory=list)
    all_off_road: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    keep: bool = False  # keep frames for the pictures


def _info(td: TensorDictBase) -> dict:
    return {key: td[key].cpu().numpy() for key in INFO_KEYS}


def _record_step(episode: _Episode, td: TensorDictBase, keep_frames: bool, coverage: bool = False) -> None:
    """Add one collected step (root = state at plan time, ``next`` = the step's outcome). With
    ``coverage``, a planner without proposals counts its plan as its single proposal (D = 0)."""
    info = _info(td)
    start = info["ego_pose"][info["substeps_valid"]][-1]
    plan = td[ACTION].cpu().numpy().astype(np.float64)
    episode.plans_map.append(np.concatenate([start[None], ego_to_map_poses(plan, start)]))
    episode.reference_progress.append(float(td[REFERENCE_PROGRESS].reshape(-1)[0]))
    proposals = td.get(PROPOSALS, None)
    if proposals is None and coverage:
        proposals = td[ACTION][None]
    if proposals is not None:
        props = proposals.cpu().numpy().astype(np.float64)
        episode.diversity.append(diversity(props))
        episode.min_l2.append(min_l2(props, td[DEMONSTRATOR_PLAN].cpu().numpy()))
        episode.all_off_road.append(bool(proposals_off_road(props, td[LABEL_SEMANTIC].cpu().numpy(), BEV_SPEC).all()))
    if keep_frames:
        episode.frames.append({"image": td[OBS_BEV].cpu().numpy(), "plan": plan, "proposals": None if proposals is None else props})
    episode.traj.add(_info(td["next"]))


def _finish(episode: _Episode, duration: float) -> dict:
    row = {"seed": episode.seed, **episode_metrics(episode.traj, episode.reference_progress, duration, episode.plans_map)}
    if episode.diversity:
        row["mean_diversity"] = float(np.mean(episode.diversity))
        row["mean_m_dp"] = row["mean_diversity"] * row["mean_pdms"]
        row["min_l2_per_step"] = [float(x) for x in episode.min_l2]
        row["scenes_all_proposals_off_road"] = int(sum(episode.all_off_road))
    return row


def _read_rows(path: Path) -> list[dict]:
    """Finished rows of a results file; a last line cut short by a killed run is dropped (its episode reruns)."""
    if not path.exists():
        return []
    lines = path.read_text().splitlines()
    rows = []
    for i, line in enumerate(lines):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            if i != len(lines) - 1:
                raise ValueError(f"{path}: line {i + 1} is not JSON; only a last, cut-off line is tolerated") from None
            logger.warning("%s: dropping a cut-off last line; that episode runs again", path)
            path.write_text("".join(f"{json.dumps(r)}\n" for r in rows))
    return rows


def _check_stamp(path: Path, stamp: dict, rows: list[dict]) -> None:
    """Finished rows are reused only for the same policy and settings: ``<scenario>.stamp.json`` records
    them (the weights' hash for a checkpoint, else its name; overrides; coverage; env config). Rows
    without a stamp (written before stamps existed) are adopted."""
    if path.exists() and rows:
        old = json.loads(path.read_text())
        same_weights = old.get("weights_sha256") == stamp.get("weights_sha256") if "weights_sha256" in old and "weights_sha256" in stamp \
            else old.get("policy") == stamp.get("policy")
        if not same_weights:
            raise ValueError(f"{path.parent}: its {len(rows)} finished rows are of {old.get('policy')!r} (weights "
                             f"{old.get('weights_sha256', '-')[:12]}), not {stamp['policy']!r} (weights {stamp.get('weights_sha256', '-')[:12]}); "
                             "use another output directory or remove the old rows")
        for key in ("overrides", "coverage", "env_config"):
            if old.get(key) != stamp[key]:
                raise ValueError(f"{path.parent}: its finished rows were run with {key} = {old.get(key)!r}, this run asks for "
                                 f"{stamp[key]!r}; use another output directory or remove the old rows")
    path.write_text(json.dumps(stamp, indent=2))


def evaluate_scenario(
    policy_name: str, scenario: str, seeds: list[int], spare: list[int], out: Path, workers: int = 1,
    env_config: dict | None = None, overrides: dict | None = None, coverage: bool = False,
) -> list[dict]:
    """Run the episodes of ``seeds`` not yet in ``<out>/<scenario>.jsonl``; returns every row of that file.
    ``overrides`` change a checkpoint's config fields at load time (e.g. ``num_inference_steps``);
    ``coverage`` measures a single-plan planner's plan as its one proposal (min-L2, off-road, D = 0)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{scenario}.jsonl"
    rows = _read_rows(path)
    _check_stamp(out / f"{scenario}.stamp.json", {
        **registry.policy_fingerprint(policy_name), "overrides": overrides or {}, "coverage": coverage, "env_config": env_config or {}}, rows)
    todo = [s for s in seeds if s not in {r["seed"] for r in rows}]
    if not todo:
        return rows
    workers = max(1, min(workers, len(todo)))
    env_config = dict(env_config or {})
    duration = env_config.get("duration") or SCENARIO_DURATIONS[scenario]
    policy = CheckedPolicy(registry.make_policy(policy_name, **({"overrides": overrides} if overrides else {})))
    # The demonstrator's plan at every state is needed only to copy it or to measure proposal coverage.
    coverage = coverage and PROPOSALS not in policy.out_keys
    needs_demonstrator = DEMONSTRATOR_PLAN in policy.in_keys or PROPOSALS in policy.out_keys or coverage
    env = make_env(scenario, env_config, num_workers=workers, episode_seeds=_deal(todo, spare, workers), demonstrator=needs_demonstrator)
    # One step per worker per batch: the loop stops right after the last wanted episode, so a worker
    # resets at most once more than it needs (SPARE_SEEDS covers that).
    collector = Collector(env, policy, frames_per_batch=workers, total_frames=-1)
    tracker = _EpisodeTracker(remaining=set(todo), duration=duration, coverage=coverage)
    progress = tqdm(total=len(todo), desc=f"{policy_name} / {scenario}", unit="ep")
    # Seeding the policy's noise from the first episode to run makes a run repeatable (the same rows to do
    # give the same episodes).
    with seeded_noise(todo[0]):
        try:
            with path.open("a") as f:
                for row, episode in _finished_episodes(collector, tracker, workers):
                    f.write(json.dumps(row) + "\n")
                    f.flush()
                    rows.append(row)
                    progress.update()
                    if episode.frames:
                        _save_pictures(episode, out / scenario, policy_name)
        finally:
            progress.close()
            collector.shutdown()
    return rows


def _finished_episodes(collector: Collector, tracker: "_EpisodeTracker", workers: int):
    """Yield ``(row, episode)`` as each wanted episode ends; stop right after the last one."""
    for batch in collector:
        batch = batch.reshape(workers, -1) if workers > 1 else batch.unsqueeze(0)
        for w in range(workers):
            for td in batch[w].unbind(0):
                finished = tracker.feed(w, td)
                if finished is not None:
                    yield finished
        if not tracker.remaining:
            return


@dataclass
class _EpisodeTracker:
    """Follows each worker's current episode through the collected steps."""

    remaining: set[int]
    duration: float
    snapshots_left: int = SNAPSHOT_EPISODES
    coverage: bool = False
    current: dict[int, _Episode] = field(default_factory=dict)

    def feed(self, worker: int, td: TensorDictBase) -> tuple[dict, _Episode] | None:
        """Add one step of ``worker``; returns ``(row, episode)`` when a wanted episode has just ended."""
        if bool(td["is_init"].reshape(-1)[0]) or worker not in self.current:
            seed = int(td["episode_seed"].reshape(-1)[0])
            keep = self.snapshots_left > 0 and seed in self.remaining
            self.snapshots_left -= keep
            self.current[worker] = _Episode(seed=seed, keep=keep)
            self.current[worker].traj.add(_info(td), is_reset=True)
        episode = self.current[worker]
        _record_step(episode, td, episode.keep, self.coverage)
        if not bool(td["next", "done"].reshape(-1)[0]):
            return None
        del self.current[worker]
        if episode.seed not in self.remaining:  # a spare seed's episode
            return None
        self.remaining.discard(episode.seed)
        return _finish(episode, self.duration), episode


def _deal(todo: list[int], spare: list[int], workers: int) -> list[int]:
    """Order seeds so that worker i gets ``todo[i::workers]`` followed by its spare seeds."""
    per_worker = [todo[i::workers] + spare[i * SPARE_SEEDS : (i + 1) * SPARE_SEEDS] for i in range(workers)]
    longest = max(len(p) for p in per_worker)
    dealt = []
    for k in range(longest):
        for p in per_worker:
            dealt.append(p[k] if k < len(p) else spare[-1])
    return dealt


def _save_pictures(episode: _Episode, prefix: Path, policy_name: str) -> None:
    from meanfuser_policy.visualize import save_plan_gif, save_plan_snapshots

    save_plan_snapshots(episode.frames, BEV_SPEC, Path(f"{prefix}_snapshots.png"), f"{policy_name}, seed {episode.seed}")
    save_plan_gif(episode.frames, BEV_SPEC, Path(f"{prefix}_rollout.gif"))


def parse_overrides(items: list[str]) -> dict:
    """``["num_inference_steps=5", "selector=\"average\""]`` -> a dict; a bare word is taken as a string."""
    overrides = {}
    for item in items:
        field_name, sep, value = item.partition("=")
        if not sep or not field_name:
            raise SystemExit(f"--override: expected FIELD=VALUE, got {item!r}")
        try:
            overrides[field_name] = json.loads(value)
        except json.JSONDecodeError:
            overrides[field_name] = value
    return overrides


def main(argv: list[str] | None = None) -> dict:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", default="reference", help=f"registered name ({', '.join(registry.list_policies())}) or a checkpoint path")
    p.add_argument("--scenarios", nargs="+", default=["highway", "merge"])
    p.add_argument("--episodes", type=int, default=100, help="episodes per scenario")
    p.add_argument("--split", default="test", help="seed range (datasets/README.md); checkpoint selection uses val")
    p.add_argument("--first-episode", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--duration", type=float, default=None, help="episode time limit [s]; default per scenario")
    p.add_argument("--out", type=Path, default=None, help="default outputs/eval/<policy>")
    p.add_argument("--override", action="append", default=[], metavar="FIELD=JSON",
                   help="checkpoint config field to change at load time, e.g. num_inference_steps=5 (repeatable)")
    args = p.parse_args(argv)
    overrides = parse_overrides(args.override)
    if args.episodes < 1:
        raise SystemExit(f"--episodes: expected >= 1, got {args.episodes}")
    if args.policy not in registry.list_policies() and not Path(args.policy).exists():
        raise SystemExit(f"--policy: unknown {args.policy!r}; registered: {registry.list_policies()}, or a checkpoint path")
    out = args.out or Path("outputs/eval") / Path(args.policy).name
    out.mkdir(parents=True, exist_ok=True)
    seeds = split_seeds(args.split, args.first_episode, args.episodes)
    spare = split_seeds(args.split, args.first_episode + args.episodes, SPARE_SEEDS * args.workers)
    results = {}
    for scenario in args.scenarios:
        rows = evaluate_scenario(args.policy, scenario, seeds, spare, out, args.workers, {"duration": args.duration}, overrides)
        results[scenario] = summarize([r for r in rows if r["seed"] in set(seeds)])
    write_summary(results, args.policy, out)
    print((out / "summary.md").read_text())
    return results


if __name__ == "__main__":
    main()
