"""Record demonstrations into a local LeRobotDataset v3.0: ``python -m meanfuser_policy.data.record``.

Episodes run in worker processes (``--workers``) and are written in seed order by the main process, so
the same arguments give the same dataset whatever the number of workers.

Never loses data:
- it refuses to write into an existing dataset directory unless ``--resume`` (append the episodes not
  recorded yet, identified by scenario and seed) or ``--overwrite`` (delete it first) is given;
- the dataset is finalized after every ``--flush-every`` episodes (default 1: about 0.2 s each) and
  reopened with ``LeRobotDataset.resume``, so even a hard kill (SIGKILL, a session that ends) leaves every
  flushed episode readable; Ctrl-C or SIGTERM finalizes at once. ``--resume`` then continues, taking
  the recorded episodes from the dataset itself and trimming the metadata file to match.

Per-episode metadata (scenario, seed, split, demonstrator style, crash/off-road, perturbed steps, env config) goes to
``meta/meanfuser_episodes.jsonl`` beside LeRobot's own metadata; the scenario is also the frame's ``task``.
"""

from __future__ import annotations

import argparse
import json
import logging
import multiprocessing as mp
import shutil
import signal
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from meanfuser_policy.data.episodes import EpisodeRecord, PerturbationConfig, record_episode
from meanfuser_policy.data.features import ACTION, FPS, META_PERTURBED, META_SEED, META_STYLE, dataset_features
from meanfuser_policy.data.splits import split_of_seed, split_seeds
from meanfuser_policy.envs.bev import BevSpec
from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, LABEL_SEMANTIC, OBS_STATE
from meanfuser_policy.envs.scenarios import SCENARIOS

logger = logging.getLogger(__name__)

EPISODES_META_FILE = "meta/meanfuser_episodes.jsonl"


def _episode_job(args: tuple) -> EpisodeRecord:
    scenario, seed, env_config, perturbation = args
    return record_episode(scenario, seed, env_config, perturbation)


def read_episode_metadata(root: Path) -> list[dict]:
    """The per-episode metadata lines of a recorded dataset."""
    path = Path(root) / EPISODES_META_FILE
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def recorded_episodes(repo_id: str, root: Path) -> set[tuple[str, int]]:
    """``(scenario, seed)`` of every episode a finalized dataset holds, read from its frames."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root)
    tasks = {int(i): name for name, i in ds.meta.tasks["task_index"].items()}
    table = ds.hf_dataset.select_columns(["episode_index", META_SEED, "task_index"]).with_format("numpy")[:]
    first = np.unique(table["episode_index"], return_index=True)[1]
    return {(tasks[int(table["task_index"][i])], int(np.ravel(table[META_SEED][i])[0])) for i in first}


def _reconcile_metadata(root: Path, present: set[tuple[str, int]]) -> set[tuple[str, int]]:
    """Keep the metadata lines of episodes the dataset holds (and of episodes that had no frame)."""
    lines = [m for m in read_episode_metadata(root) if (m["scenario"], m["seed"]) in present or m["episode_index"] is None]
    path = Path(root) / EPISODES_META_FILE
    path.write_text("".join(json.dumps(m) + "\n" for m in lines))
    return present | {(m["scenario"], m["seed"]) for m in lines}


def _open_dataset(repo_id: str, root: Path, spec: BevSpec, resume: bool, overwrite: bool):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    if root.exists() and overwrite:
        shutil.rmtree(root)
    if root.exists() and resume and not (root / "meta" / "episodes").exists():
        # Created, then stopped before its first episode was finalized: nothing in it can be read.
        logger.warning("--resume: %s holds no finished episode; starting it anew", root)
        shutil.rmtree(root)
    if root.exists():
        if not resume:
            raise FileExistsError(f"--root: {root} already exists; pass --resume to append to it or --overwrite to replace it")
        dataset = LeRobotDataset.resume(repo_id, root=root)
        expected = dataset_features(spec)
        for key in (OBS_BEV, LABEL_SEMANTIC):
            got = tuple(dataset.meta.features[key]["shape"])
            if got != tuple(expected[key]["shape"]):
                raise ValueError(f"--resume: {key} in {root} has shape {got}, this run would write {tuple(expected[key]['shape'])}")
        return dataset
    return LeRobotDataset.create(repo_id, fps=FPS, features=dataset_features(spec), root=root, robot_type="highway-env", use_videos=False)


def _write_episode(dataset, record: EpisodeRecord) -> None:
    style = record.style.as_array()
    for frame in record.frames:
        dataset.add_frame(
            {
                OBS_BEV: frame[OBS_BEV],
                OBS_STATE: frame[OBS_STATE],
                LABEL_SEMANTIC: frame[LABEL_SEMANTIC],
                ACTION: frame["action"],
                META_SEED: np.array([record.seed], dtype=np.int64),
                META_STYLE: style,
                META_PERTURBED: np.array([int(frame["perturbed"])], dtype=np.int64),
                "task": record.scenario,
            }
        )
    dataset.save_episode()


def record(
    root: Path,
    repo_id: str,
    scenarios: list[str],
    episodes: int,
    split: str = "train",
    first_episode: int = 0,
    workers: int = 1,
    resume: bool = False,
    overwrite: bool = False,
    env_config: dict | None = None,
    perturbation: PerturbationConfig | None = None,
    flush_every: int = 1,
) -> dict:
    """Record ``episodes`` episodes of each scenario; returns a summary (frames, time, frames per second)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    for scenario in scenarios:
        if scenario not in SCENARIOS:
            raise ValueError(f"--scenarios: got {scenario!r}, expected some of {sorted(SCENARIOS)}")
    if workers < 1:
        raise ValueError(f"--workers: expected >= 1, got {workers}")
    if flush_every < 1:
        raise ValueError(f"--flush-every: expected >= 1 episodes, got {flush_every}")
    env_config = dict(env_config or {})
    spec = BevSpec(**env_config.get("bev", {}))
    root = Path(root)
    dataset = _open_dataset(repo_id, root, spec, resume, overwrite)
    existed = dataset.meta.total_episodes > 0
    done = _reconcile_metadata(root, recorded_episodes(repo_id, root)) if existed else set()
    jobs = [
        (scenario, seed, env_config, perturbation)
        for seed in split_seeds(split, first_episode, episodes)
        for scenario in scenarios
        if (scenario, seed) not in done
    ]
    logger.info("recording %d episodes (%d already in %s)", len(jobs), len(done), root)
    meta_path = root / EPISODES_META_FILE
    meta_path.parent.mkdir(parents=True, exist_ok=True)
    frames = 0
    unflushed = 0  # episodes saved since the last finalize
    start = time.perf_counter()
    previous_sigterm = signal.signal(signal.SIGTERM, signal.default_int_handler)
    pool = mp.get_context("spawn").Pool(workers) if workers > 1 else None
    try:
        results = pool.imap(_episode_job, jobs) if pool else map(_episode_job, jobs)
        for record_ in tqdm(results, total=len(jobs), desc="episodes", unit="ep"):
            if record_.frames:
                _write_episode(dataset, record_)
                episode_index = dataset.meta.total_episodes - 1
            else:
                episode_index = None
                logger.warning("%s seed %d ended after %d steps: no frame with a full 4 s future", record_.scenario, record_.seed, record_.steps)
            frames += len(record_.frames)
            line = {
                "episode_index": episode_index, "scenario": record_.scenario, "seed": record_.seed,
                "split": split_of_seed(record_.seed), "style": record_.style.as_dict(), "frames": len(record_.frames),
                "steps": record_.steps, "crashed": record_.crashed, "off_road": record_.off_road,
                "perturbed_steps": record_.perturbed_steps, "env_config": env_config,
            }
            # The line goes first: a kill before the flush leaves an extra line, which --resume trims.
            _append_line(meta_path, line)
            unflushed += bool(record_.frames)
            if unflushed >= flush_every:
                dataset.finalize()
                dataset = LeRobotDataset.resume(repo_id, root=root)
                unflushed = 0
    except KeyboardInterrupt:
        logger.warning("interrupted: finalizing the %d episodes recorded so far; rerun with --resume to continue", dataset.meta.total_episodes)
    finally:
        if pool:
            pool.terminate()
        signal.signal(signal.SIGTERM, previous_sigterm)
        if dataset.has_pending_frames():  # an episode cut short is dropped whole; --resume redoes it
            dataset.clear_episode_buffer()
        dataset.finalize()
    elapsed = time.perf_counter() - start
    return {"episodes": len(jobs), "frames": frames, "seconds": elapsed, "frames_per_second": frames / max(elapsed, 1e-9)}


def _append_line(path: Path, line: dict) -> None:
    with path.open("a") as f:
        f.write(json.dumps(line) + "\n")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--root", type=Path, required=True, help="dataset directory (must not exist unless --resume/--overwrite)")
    p.add_argument("--repo-id", default=None, help="LeRobot repo id; default local/<root name>")
    p.add_argument("--scenarios", nargs="+", default=["highway"], help=f"any of {sorted(SCENARIOS)}")
    p.add_argument("--episodes", type=int, default=20, help="episodes per scenario")
    p.add_argument("--split", default="train", help="seed range: train, val or test (datasets/README.md)")
    p.add_argument("--first-episode", type=int, default=0, help="offset of the first seed inside the split")
    p.add_argument("--workers", type=int, default=1, help="worker processes")
    p.add_argument("--duration", type=float, default=None, help="episode time limit [s]; default per scenario")
    p.add_argument("--perturb-prob", type=float, default=PerturbationConfig.prob, help="per-step probability of a perturbation")
    p.add_argument(
        "--scenario-config", type=json.loads, default={},
        help='highway-env overrides as JSON, e.g. \'{"lanes_count": 4, "vehicles_density": 1.5}\'',
    )
    p.add_argument("--bev-height", type=int, default=BevSpec.height_px)
    p.add_argument("--bev-width", type=int, default=BevSpec.width_px)
    p.add_argument("--flush-every", type=int, default=1, help="finalize the dataset after this many episodes (hard-kill safety)")
    p.add_argument("--resume", action="store_true", help="append the missing episodes to an existing dataset")
    p.add_argument("--overwrite", action="store_true", help="delete an existing dataset first")
    return p


def main(argv: list[str] | None = None) -> dict:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        raise SystemExit(f"--episodes: expected >= 1, got {args.episodes}")
    if args.resume and args.overwrite:
        raise SystemExit("--resume and --overwrite: choose one")
    if not isinstance(args.scenario_config, dict):
        raise SystemExit(f"--scenario-config: expected a JSON object, got {args.scenario_config!r}")
    env_config = {
        "duration": args.duration, "scenario_config": args.scenario_config,
        "bev": {"height_px": args.bev_height, "width_px": args.bev_width},
    }
    try:
        summary = record(
            root=args.root, repo_id=args.repo_id or f"local/{args.root.name}", scenarios=args.scenarios,
            episodes=args.episodes, split=args.split, first_episode=args.first_episode, workers=args.workers,
            resume=args.resume, overwrite=args.overwrite, env_config=env_config,
            perturbation=PerturbationConfig(prob=args.perturb_prob), flush_every=args.flush_every,
        )
    except (ValueError, FileExistsError) as err:
        raise SystemExit(f"meanfuser-record: {err}") from err
    logger.info("wrote %d frames in %.1f s (%.1f frames/s) to %s", summary["frames"], summary["seconds"], summary["frames_per_second"], args.root)
    return summary


if __name__ == "__main__":
    main()
