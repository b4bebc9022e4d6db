"""Choose a training run's checkpoint closed loop on the VALIDATION seeds, never the test seeds.

``python -m meanfuser_policy.eval.select_checkpoint --run outputs/train/meanfuser``: every saved
checkpoint (or the ``--last`` N) of the LeRobot run (``checkpoints/<step>/pretrained_model``) drives ``--episodes`` validation
episodes per scenario; the one with the best mean episode-level PDMS over the scenarios wins (ties: the
later step). Rows go to ``<run>/selection/<step>/<scenario>.jsonl`` as they finish (a rerun resumes),
the decision to ``<run>/selection.json``, and ``<run>/best`` links to the winner.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from meanfuser_policy.data.splits import split_seeds
from meanfuser_policy.eval.run import SPARE_SEEDS, evaluate_scenario
from meanfuser_policy.eval.summary import summarize

logger = logging.getLogger(__name__)


def checkpoints(run: Path) -> list[Path]:
    """The run's ``pretrained_model`` directories, by step."""
    found = sorted(p for p in (run / "checkpoints").glob("[0-9]*/pretrained_model") if (p / "model.safetensors").exists())
    if not found:
        raise FileNotFoundError(f"--run {run}: no checkpoints/<step>/pretrained_model with model.safetensors")
    return found


def select(
    run: Path, scenarios: list[str], episodes: int, workers: int = 2, duration: float | None = None, last: int | None = None
) -> dict:
    seeds = split_seeds("val", 0, episodes)
    spare = split_seeds("val", episodes, SPARE_SEEDS * workers)
    table = {}
    for ckpt in checkpoints(run)[-last if last else 0 :]:
        step = ckpt.parent.name
        scores = {}
        for scenario in scenarios:
            rows = evaluate_scenario(str(ckpt), scenario, seeds, spare, run / "selection" / step, workers, {"duration": duration})
            summary = summarize([r for r in rows if r["seed"] in set(seeds)])
            scores[scenario] = {"episode_pdms": summary["episode_pdms"]["mean"], "collision": summary["collision"]["mean"]}
        table[step] = {"scenarios": scores, "score": float(np.mean([s["episode_pdms"] for s in scores.values()]))}
        logger.info("checkpoint %s: validation episode PDMS %.3f", step, table[step]["score"])
    best = max(table, key=lambda s: (table[s]["score"], s))
    decision = {"split": "val", "episodes_per_scenario": episodes, "scenarios": scenarios, "best": best, "checkpoints": table}
    (run / "selection.json").write_text(json.dumps(decision, indent=2))
    link = run / "best"
    if link.is_symlink() or link.exists():
        link.unlink()
    link.symlink_to(Path("checkpoints") / best / "pretrained_model")
    return decision


def main(argv: list[str] | None = None) -> dict:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", type=Path, required=True, help="lerobot-train --output_dir")
    p.add_argument("--scenarios", nargs="+", default=["highway", "merge"])
    p.add_argument("--episodes", type=int, default=10, help="validation episodes per scenario and checkpoint")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--duration", type=float, default=None, help="episode time limit [s]; default per scenario")
    p.add_argument("--last", type=int, default=None, help="only the last N checkpoints (default: all)")
    args = p.parse_args(argv)
    decision = select(args.run, args.scenarios, args.episodes, args.workers, args.duration, args.last)
    print(json.dumps({k: v for k, v in decision.items() if k != "checkpoints"}))
    return decision


if __name__ == "__main__":
    main()
