"""Benchmark runner (issue 5): train, select on validation seeds, evaluate on test seeds, every cell.

``python -m meanfuser_policy.benchmark.runner [--cells NAME ...]`` runs the cells of
:mod:`meanfuser_policy.benchmark.cells` in order. Each stage resumes what an earlier run left:

1. train: ``lerobot-train`` into ``outputs/benchmark/<run>`` (``--resume`` from the last checkpoint of a
   cut-off run; skipped when the final checkpoint exists; evaluation-only cells reuse their run);
2. select: the last ``--select-last`` checkpoints drive ``--val-episodes`` validation episodes per
   scenario (:mod:`meanfuser_policy.eval.select_checkpoint`; skipped when ``selection.json`` exists);
3. evaluate: ``--episodes`` test episodes per scenario into ``reports/benchmark/eval/<cell>`` (finished
   episodes are kept and skipped on rerun);
4. record: one line per finished cell in ``reports/benchmark/results.jsonl``, written at once; a cell
   already there is skipped;
5. report: ``reports/benchmark.md`` is rewritten after every cell (:mod:`meanfuser_policy.benchmark.report`);
   after each trained MeanFuser-family cell its selector-sensitivity row
   (:mod:`meanfuser_policy.eval.selector_sensitivity`, skipped per checkpoint already measured) and after
   each trained cell its plan-consistency rows (:mod:`meanfuser_policy.eval.plan_consistency`, likewise);
   once every cell is done, the speed rows (:mod:`meanfuser_policy.benchmark.speed`, skipped when
   ``speed_cpu.json`` exists), any of those rows still missing and the GMN component figures of the
   MeanFuser cell.

Run nothing else on the machine meanwhile: two CPU-bound jobs on 2 cores slow each other several-fold.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from meanfuser_policy.benchmark import report, speed
from meanfuser_policy.benchmark.cells import BUDGET, CELLS, SHARED_POLICY, Cell, cell
from meanfuser_policy.data.splits import split_seeds
from meanfuser_policy.eval import plan_consistency, selector_sensitivity
from meanfuser_policy.eval.jsonl_rows import read_rows
from meanfuser_policy.eval.run import SPARE_SEEDS, evaluate_scenario
from meanfuser_policy.eval.select_checkpoint import select
from meanfuser_policy.eval.summary import summarize, write_summary
from meanfuser_policy.model import gmn_report

logger = logging.getLogger(__name__)

LOADER_WORKERS = 2
TRAIN_ENV = {"OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1"}
"""How ``lerobot-train`` shares the 2 cores: one torch thread for the update and two loader processes.
LeRobot's loader spends ~18 ms of CPU per sample on a 2-frame history query (5 ms without), as much as
the update itself; measured over steps 41-60 of MeanFuser: 0.78 s/step with 2 torch threads and 1
loader, 0.55 with 1 thread and 1 loader, 0.50 with 1 thread and 2 loaders. The sampler (and so every
batch) is the same whatever the worker count."""


def _flag(value) -> str:
    """A config value as draccus parses it on the command line."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (tuple, list)):
        return "[" + ",".join(_flag(v) for v in value) + "]"
    return str(value)


def train_command(c: Cell, run: Path, data: Path, steps: int, batch_size: int) -> list[str]:
    """The ``lerobot-train`` command line of a fresh run (the shared budget plus the cell's fields)."""
    # This package's planners share the encoder and optimiser fields and decay over the whole run.
    fields = {**SHARED_POLICY, "scheduler_decay_steps": steps, **c.policy} if c.shared else dict(c.policy)
    return [
        sys.executable, "-m", "lerobot.scripts.lerobot_train", f"--policy.type={c.policy_type}",
        f"--dataset.repo_id=local/{data.name}", f"--dataset.root={data}", "--policy.push_to_hub=false", "--policy.device=cpu",
        f"--steps={steps}", f"--batch_size={batch_size}", f"--seed={c.seed}",
        f"--save_freq={max(1, steps // 4)}", "--log_freq=50", f"--num_workers={LOADER_WORKERS}", "--wandb.enable=false",
        f"--output_dir={run}", f"--job_name={c.run_name}", *(f"--policy.{k}={_flag(v)}" for k, v in fields.items()),
    ]


def train(c: Cell, run: Path, data: Path, steps: int, batch_size: int) -> None:
    final = run / "checkpoints" / f"{steps:06d}" / "pretrained_model" / "model.safetensors"
    if final.exists():
        return
    last = run / "checkpoints" / "last" / "pretrained_model" / "train_config.json"
    if last.exists():
        logger.info("%s: resuming the cut-off training run in %s", c.run_name, run)
        command = [sys.executable, "-m", "lerobot.scripts.lerobot_train", f"--config_path={last}", "--resume=true", f"--steps={steps}"]
    else:
        if run.exists():  # lerobot-train refuses an existing output dir; one without a checkpoint holds nothing
            logger.warning("%s: %s has no checkpoint yet; starting it again", c.run_name, run)
            shutil.rmtree(run)
        command = train_command(c, run, data, steps, batch_size)
    logger.info("%s: %s", c.run_name, " ".join(command[2:]))
    subprocess.run(command, check=True, env={**os.environ, **TRAIN_ENV})


def validation_scores(decision: dict) -> dict[str, float]:
    """Each candidate checkpoint's selection score, kept in the results line: ``selection.json`` lives in
    the run folder under outputs/, which a fresh machine does not have."""
    return {step: round(v["score"], 4) for step, v in decision["checkpoints"].items()}


def run_cell(c: Cell, args: argparse.Namespace) -> dict:
    """Train (unless evaluation-only), select and evaluate one cell; returns its results line."""
    run = args.runs / c.run_name
    if c.trained_by is None:
        train(c, run, args.data, args.steps, args.batch_size)
    elif not (run / "checkpoints").exists():
        raise FileNotFoundError(f"cell {c.name}: evaluates the run of {c.trained_by!r}, which is not trained yet ({run})")
    selection_file = run / "selection.json"
    if selection_file.exists():
        decision = json.loads(selection_file.read_text())
    else:
        decision = select(run, args.scenarios, args.val_episodes, args.workers, last=args.select_last)
    seeds = split_seeds("test", 0, args.episodes)
    spare = split_seeds("test", args.episodes, SPARE_SEEDS * args.workers)
    out = args.eval_root / c.name
    results = {}
    for scenario in args.scenarios:
        rows = evaluate_scenario(str(run / "best"), scenario, seeds, spare, out, args.workers, overrides=c.eval_overrides,
                                  coverage="modules" in c.groups)
        results[scenario] = summarize([r for r in rows if r["seed"] in set(seeds)])
    write_summary(results, c.name, out)
    return {
        "cell": c.name, **{k: v for k, v in asdict(c).items() if k != "name"}, "shared_policy": SHARED_POLICY if c.shared else None,
        "budget": {"steps": args.steps, "batch_size": args.batch_size}, "checkpoint": decision["best"],
        "validation_scores": validation_scores(decision),
        "test_episodes_per_scenario": args.episodes, "scenarios": results,
    }


def finished_cells(path: Path) -> set[str]:
    if not path.exists():
        return set()
    return {json.loads(line)["cell"] for line in path.read_text().splitlines() if line.strip()}


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cells", nargs="+", default=None, help=f"default: all, in order ({', '.join(c.name for c in CELLS)})")
    p.add_argument("--data", type=Path, default=Path("data/demos_train"))
    p.add_argument("--runs", type=Path, default=Path("outputs/benchmark"))
    p.add_argument("--eval-root", type=Path, default=Path("reports/benchmark/eval"))
    p.add_argument("--results", type=Path, default=Path("reports/benchmark/results.jsonl"))
    p.add_argument("--val-data", type=Path, default=Path("data/demos_val"), help="frames of the GMN component figures")
    p.add_argument("--reference", type=Path, default=Path("reports/eval"), help="the reference rows (recipes/eval_reference.sh)")
    p.add_argument("--report", type=Path, default=Path("reports/benchmark.md"))
    p.add_argument("--scenarios", nargs="+", default=["highway", "merge"])
    p.add_argument("--steps", type=int, default=BUDGET["steps"])
    p.add_argument("--batch-size", type=int, default=BUDGET["batch_size"])
    p.add_argument("--episodes", type=int, default=100, help="test episodes per scenario")
    p.add_argument("--val-episodes", type=int, default=10, help="validation episodes per scenario and checkpoint")
    p.add_argument("--select-last", type=int, default=2, help="checkpoints compared on the validation seeds")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    todo = [cell(n) for n in args.cells] if args.cells else list(CELLS)
    done = finished_cells(args.results)
    args.results.parent.mkdir(parents=True, exist_ok=True)
    for c in tqdm([c for c in todo if c.name not in done], desc="benchmark cells", unit="cell"):
        record = run_cell(c, args)
        with args.results.open("a") as f:
            f.write(json.dumps(record) + "\n")
        logger.info("%s: done (%s)", c.name, ", ".join(f"{s} ep. PDMS {r['episode_pdms']['mean']:.3f}" for s, r in record["scenarios"].items()))
        measure_selectors(args, {c.name})  # now, while its checkpoint is surely on this machine
        measure_plan_consistency(args, {c.name})
        write_report(args)
    done = finished_cells(args.results)
    if all(c.name in done for c in CELLS):  # a partial --cells run leaves these to the full one
        finish(args, done)


def write_report(args: argparse.Namespace) -> None:
    report.write_report(args.results, args.reference, args.eval_root.parent, args.report)
    logger.info("report: %s", args.report)


def trained_checkpoints(args: argparse.Namespace, names: set[str]) -> list[tuple[Cell, Path]]:
    """The cells among ``names`` that train a run of their own, each with its selected checkpoint."""
    return [(c, args.runs / c.run_name / "best") for c in CELLS if c.name in names and c.trained_by is None]


def measure_selectors(args: argparse.Namespace, names: set[str]) -> None:
    """Selector-sensitivity rows for the trained MeanFuser-family cells among ``names`` not yet measured."""
    sensitivity = args.eval_root.parent / report.SENSITIVITY_FILE
    measured = read_rows(sensitivity)
    missing = [str(checkpoint) for c, checkpoint in trained_checkpoints(args, names)
               if c.policy_type == "meanfuser" and str(checkpoint) not in measured]
    if missing:
        selector_sensitivity.main(["--policy", *missing, "--dataset", str(args.val_data), "--steps", "10", "--out", str(sensitivity)])


def measure_plan_consistency(args: argparse.Namespace, names: set[str]) -> None:
    """Plan-consistency rows (3 validation highway episodes) for the trained cells among ``names`` not yet
    measured whose checkpoint is on this machine (a cell finished on an earlier machine has none here)."""
    out = args.eval_root.parent / report.CONSISTENCY_FILE
    measured = {r["policy"] for r in read_rows(out, plan_consistency.ROW_KEY).values()}
    for c, checkpoint in trained_checkpoints(args, names):
        if str(checkpoint) in measured:
            continue
        if checkpoint.exists():
            plan_consistency.main(["--policy", str(checkpoint), "--out", str(out)])
        else:
            logger.warning("%s: no checkpoint at %s, plan consistency not measured", c.name, checkpoint)


def finish(args: argparse.Namespace, done: set[str]) -> None:
    """The stages that need every cell's run (or none): speed rows, selector sensitivity, GMN figures, the report."""
    bench = args.eval_root.parent
    if not (bench / "speed_cpu.json").exists():
        speed.main(["--out", str(bench / "speed_cpu.json")])
    measure_selectors(args, done)
    measure_plan_consistency(args, done)
    figures = bench / "multimodality"
    if "meanfuser" in done and not (figures / "gmn_proposals.png").exists():
        gmn_report.main(["--checkpoint", str(args.runs / "meanfuser" / "best"), "--dataset", str(args.val_data), "--out", str(figures)])
    write_report(args)


if __name__ == "__main__":
    main()
