"""``reports/benchmark.md`` from the runner's results, the reference rows and the speed figures.

``python -m meanfuser_policy.benchmark.report`` (the runner calls it after every cell, so the report
fills in as cells finish; a cell not run yet shows as such). Inputs:

- ``reports/benchmark/results.jsonl``: one line per finished cell (:mod:`meanfuser_policy.benchmark.runner`);
- ``reports/eval/{reference,demonstrator,constant_velocity}/summary.json``: the reference rows, same
  test seeds and harness (``recipes/eval_reference.sh``);
- ``reports/benchmark/speed_{cpu,cuda}.json`` (:mod:`meanfuser_policy.benchmark.speed`);
- ``reports/benchmark/selector_sensitivity.jsonl`` (:mod:`meanfuser_policy.eval.selector_sensitivity`);
- ``reports/benchmark/discussion.md``: the hand-written reading of the measured rows, appended as is.

Every number in the tables is read from those files; the bars of issue 5 are judged from them here.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from meanfuser_policy.benchmark.cells import BUDGET, CELLS, SHARED_POLICY
from meanfuser_policy.benchmark.report_plots import SCENARIOS, plot_pdms, plot_speed_quality, plot_sweep
from meanfuser_policy.eval.plan_consistency import ROW_KEY as CONSISTENCY_KEY
from meanfuser_policy.eval.jsonl_rows import read_rows
from meanfuser_policy.eval.summary import mean_interval

logger = logging.getLogger(__name__)

REFERENCE_ROWS = {"reference": "reference planner", "demonstrator": "demonstrator (recorded expert)", "constant_velocity": "constant velocity"}
LABELS = {c.name: c.label for c in CELLS}
PROPOSALS = {c.name: c.proposals for c in CELLS}
MAIN_METRICS = (("mean_nc", "NC"), ("mean_dac", "DAC"), ("mean_ttc", "TTC"), ("mean_c", "C"), ("mean_ep", "EP"),
                ("mean_pdms", "PDMS"), ("mean_lk", "LK"), ("mean_hc", "HC"), ("mean_ec", "EC"), ("mean_epdms", "EPDMS"))


def read_results(path: Path) -> dict[str, dict]:
    if not path.exists():
        return {}
    return {r["cell"]: r for r in (json.loads(line) for line in path.read_text().splitlines() if line.strip())}


def read_reference(root: Path) -> dict[str, dict]:
    rows = {}
    for name in REFERENCE_ROWS:
        f = root / name / "summary.json"
        if f.exists():
            rows[name] = {"cell": name, "scenarios": json.loads(f.read_text())["scenarios"]}
    return rows


def _mean(s: dict | None, key: str) -> float | None:
    v = (s or {}).get(key)
    return None if v is None else (v["mean"] if isinstance(v, dict) else v)


def _f(x: float | None, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def _ci(s: dict, key: str) -> str:
    v = s.get(key)
    return "-" if v is None else f"{v['mean']:.3f} [{v['low']:.3f}, {v['high']:.3f}]"


def _rate(s: dict, key: str) -> str:
    v = s.get(key)
    if v is None:
        return "-"
    n = s["episodes"]
    return f"{round(v['mean'] * n)} / {n} [{100 * v['low']:.1f}, {100 * v['high']:.1f} %]"


def main_table(rows: dict[str, dict], scenario: str, names: list[str]) -> list[str]:
    head = ["method", "ep. PDMS", *(n for _, n in MAIN_METRICS), "collision", "off-road", "speed [m/s]"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for name in names:
        label = REFERENCE_ROWS.get(name) or LABELS.get(name, name)
        r = rows.get(name)
        if r is None:
            lines.append(f"| {label} | not run yet |" + " |" * (len(head) - 2))
            continue
        s = r["scenarios"][scenario]
        lines.append(f"| {label} | {_ci(s, 'episode_pdms')} | " + " | ".join(_f(_mean(s, k)) for k, _ in MAIN_METRICS)
                     + f" | {_rate(s, 'collision')} | {_rate(s, 'off_road')} | {_f(_mean(s, 'mean_speed'), 1)} |")
    return lines


def proposal_table(rows: dict[str, dict], names: list[str], with_pdms: bool = True) -> list[str]:
    """Per method, per scenario (highway / merge): ep. PDMS, proposals, coverage, all-off-road scenes, D, M_DP."""
    head = ["method", "proposals"] + (["ep. PDMS"] if with_pdms else []) + [
        "min-L2 > 0.2 m", "min-L2 > 0.5 m", "scenes all proposals off road", "D", "M_DP"]
    lines = ["Each cell: highway / merge.", "", "| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for name in names:
        r = rows.get(name)
        label = LABELS.get(name, name)
        k = PROPOSALS[name]
        if r is None:
            lines.append(f"| {label} | {k} | not run yet |" + " |" * (len(head) - 3))
            continue
        ss = [r["scenarios"][sc] for sc in SCENARIOS]

        def both(fn) -> str:
            return " / ".join(fn(s) for s in ss)

        cols = [label, str(k)]
        if with_pdms:
            cols.append(both(lambda s: _f(_mean(s, "episode_pdms"))))
        cols += [both(lambda s: _pct(s.get("share_min_l2_above_0.2m"))), both(lambda s: _pct(s.get("share_min_l2_above_0.5m"))),
                 both(lambda s: str(s.get("scenes_all_proposals_off_road", "-"))),
                 both(lambda s: _f(_mean(s, "mean_diversity"))), both(lambda s: _f(_mean(s, "mean_m_dp")))]
        lines.append("| " + " | ".join(cols) + " |")
    return lines


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def seeds_table(rows: dict[str, dict]) -> list[str]:
    lines = ["| method | scenario | seed 1000 | seed 1001 | mean | half range |", "|---|---|---|---|---|---|"]
    for repeat in (c.name for c in CELLS if c.name.endswith("_seed2")):
        base = repeat.removesuffix("_seed2")
        a, b = rows.get(base), rows.get(repeat)
        for sc in SCENARIOS:
            if a is None or b is None:
                lines.append(f"| {LABELS[base]} | {sc} | {_f(_mean((a or {}).get('scenarios', {}).get(sc), 'episode_pdms'))} | "
                             f"{'not run yet' if b is None else _f(_mean(b['scenarios'][sc], 'episode_pdms'))} | - | - |")
                continue
            x, y = _mean(a["scenarios"][sc], "episode_pdms"), _mean(b["scenarios"][sc], "episode_pdms")
            ca, cb = _mean(a["scenarios"][sc], "collision"), _mean(b["scenarios"][sc], "collision")
            lines.append(f"| {LABELS[base]} | {sc} | {x:.3f} ({100 * ca:.0f} % coll.) | {y:.3f} ({100 * cb:.0f} % coll.) | "
                         f"{(x + y) / 2:.3f} | {abs(x - y) / 2:.3f} |")
    return lines


SENSITIVITY_FILE = "selector_sensitivity.jsonl"
"""Rows of :mod:`meanfuser_policy.eval.selector_sensitivity`, one per MeanFuser-family checkpoint."""


def selector_table(root: Path) -> list[str]:
    """How far each selector's plan moves when its proposals are swapped (held-out frames)."""
    f = root / SENSITIVITY_FILE
    if not f.exists():
        return ["not measured yet: `python -m meanfuser_policy.eval.selector_sensitivity --policy outputs/benchmark/<cell>/best --steps 10`"]
    rows = {Path(checkpoint).parent.name: r for checkpoint, r in read_rows(f).items()}
    lines = ["| method | selector | another scene's proposals: proposals / plan move [m] | one mode only: proposals / plan move [m] | "
             "10 sampler steps: proposals / plan move [m] | plan error [m] | nearest proposal error [m] |",
             "|---|---|---|---|---|---|---|"]
    for name in [c.name for c in CELLS if c.name in rows] + [n for n in rows if n not in LABELS]:
        r = rows[name]

        def pair(key: str) -> str:
            return f"{r[key + '_proposal_move']:.2f} / {r[key + '_plan_move']:.3f}" if key + "_plan_move" in r else "-"

        lines.append(f"| {LABELS.get(name, name)} | {r['selector']} | {pair('other_scene')} | {pair('all_first')} | {pair('steps10')} | "
                     f"{_f(r.get('plan_error'), 2)} | {_f(r.get('best_proposal_error'), 2)} |")
    return lines


CONSISTENCY_FILE = "plan_consistency.jsonl"
"""Rows of :mod:`meanfuser_policy.eval.plan_consistency`, one per checkpoint, scenario and validation seed."""


def consistency_table(root: Path) -> list[str]:
    """How often each planner's pick and planned speed change between consecutive plans (validation episodes)."""
    f = root / CONSISTENCY_FILE
    if not f.exists():
        return ["not measured yet: `python -m meanfuser_policy.eval.plan_consistency --policy outputs/benchmark/<cell>/best "
                f"--out reports/benchmark/{CONSISTENCY_FILE}`"]
    by_cell: dict[str, list[dict]] = {}
    for r in read_rows(f, CONSISTENCY_KEY).values():
        by_cell.setdefault(Path(r["policy"]).parent.name, []).append(r)
    lines = ["| method | scenario | episodes (validation seeds) | pick changed [steps] | plan speed change per step [m/s] |",
             "|---|---|---|---|---|"]
    for name in [c.name for c in CELLS if c.name in by_cell] + [n for n in by_cell if n not in LABELS]:
        for scenario in sorted({r["scenario"] for r in by_cell[name]}):
            rs = sorted((r for r in by_cell[name] if r["scenario"] == scenario), key=lambda r: r["seed"])
            picks = ", ".join("-" if r["pick_changes"] is None else f"{r['pick_changes']} of {r['steps'] - 1}" for r in rs)
            speeds = ", ".join(f"{r['mean_speed_change']:.2f}" for r in rs)
            lines.append(f"| {LABELS.get(name, name)} | {scenario} | {len(rs)} | {picks} | {speeds} |")
    return lines


def speed_section(root: Path) -> list[str]:
    lines = []
    for device in ("cpu", "cuda"):
        f = root / f"speed_{device}.json"
        if f.exists():
            lines += [f"### {device.upper()}", "", f.with_suffix(".md").read_text().rstrip(), ""]
        elif device == "cpu":
            lines += ["### CPU", "", "not measured yet: `python -m meanfuser_policy.benchmark.speed`", ""]
        else:
            lines += ["### GPU", "", "No GPU was lent to this project's sessions so far; on one, `bash recipes/benchmark_speed.sh` "
                      "(DEVICE=cuda) writes `speed_cuda.json` and this section picks it up.", ""]
    return lines


def paired_difference(eval_root: Path, a: str | list[str], b: str | list[str], scenario: str) -> tuple[float, float, float, int] | None:
    """Mean episode-PDMS difference ``a - b`` over the test seeds both sides drove, with its 95 % interval.

    A side may be several cells (a row and its training-seed repeats): per test seed it counts as their mean,
    so the interval covers the test seeds' spread, not the training seeds' (two seeds cannot estimate that).
    """
    def load(name: str) -> dict[int, float]:
        f = eval_root / name / f"{scenario}.jsonl"
        return {} if not f.exists() else {r["seed"]: r["episode_pdms"] for r in map(json.loads, f.read_text().splitlines())}

    def side(names: str | list[str]) -> dict[int, float]:
        runs = [load(n) for n in ([names] if isinstance(names, str) else names)]
        common = set.intersection(*(set(r) for r in runs))
        return {s: float(np.mean([r[s] for r in runs])) for s in common}

    x, y = side(a), side(b)
    seeds = sorted(set(x) & set(y))
    if len(seeds) < 2:
        return None
    mean, low, high = mean_interval(np.array([x[s] - y[s] for s in seeds]))
    return mean, low, high, len(seeds)


def training_seeds(name: str, rows: dict[str, dict]) -> list[str]:
    """The cell and its training-seed repeat where that has run: the PDMS bars judge a row by its seeds' mean."""
    return [n for n in (name, name + "_seed2") if n in rows]


def _seeds_note(cells: list[str]) -> str:
    return f", mean of {len(cells)} training seeds" if len(cells) > 1 else ""


def bars(rows: dict[str, dict], speed: dict | None, eval_root: Path) -> list[str]:
    """Issue 5's bars, judged from the measured rows (or "open" where a row is missing)."""
    lines = ["| bar | measured | verdict |", "|---|---|---|"]
    mf = rows.get("meanfuser")
    learned = [c.name for c in CELLS if "main" in c.groups and c.name != "meanfuser"]
    for sc in SCENARIOS:
        if mf is None:
            lines.append(f"| MeanFuser ep. PDMS >= every learned baseline, {sc} | - | open |")
            continue
        seeds = {n: training_seeds(n, rows) for n in ["meanfuser", *learned] if n in rows}
        pdms = {n: [_mean(rows[c]["scenarios"][sc], "episode_pdms") for c in cells] for n, cells in seeds.items()}
        m = float(np.mean(pdms.pop("meanfuser")))
        done = {n: float(np.mean(v)) for n, v in pdms.items()}
        beaten = [n for n, v in done.items() if v > m]
        missing = [n for n in learned if n not in rows]
        best = max(done, key=done.get) if done else None
        text = f"MeanFuser {m:.3f}{_seeds_note(seeds['meanfuser'])}; best other " + (
            f"{done[best]:.3f} ({best}{_seeds_note(seeds[best])})" if best else "-")
        verdict = "fails: " + ", ".join(beaten) + " higher" if beaten else ("holds" if not missing else f"holds so far ({len(missing)} row{'s' if len(missing) > 1 else ''} open)")
        if best:
            diff = paired_difference(eval_root, seeds["meanfuser"], seeds[best], sc)
            if diff:
                text += f"; paired over {diff[3]} seeds, MeanFuser - {best} = {diff[0]:+.3f} [{diff[1]:+.3f}, {diff[2]:+.3f}]"
            half_range = (max(pdms[best]) - min(pdms[best])) / 2
            if beaten and diff and diff[2] > 0:
                verdict += " (the paired interval includes 0: a tie within this evaluation's resolution)"
            elif beaten and len(pdms[best]) > 1 and done[best] - m < half_range:
                verdict += f" (by less than the half range between {best}'s training seeds, {half_range:.3f})"
        lines.append(f"| MeanFuser ep. PDMS >= every learned baseline, {sc} | {text} | {verdict} |")
    if speed:
        by = {r["method"]: r for r in speed["rows"]}
        for other, label in (("diffusiondrive", "DiffusionDrive-style head"), ("flow_matching_n10", "10-step flow matching head")):
            if other in by:
                ratio = by[other]["head_b1_ratio"]
                lines.append(f"| MeanFuser planning head >= 5x faster than the {label}, batch 1, CPU | {ratio:.2f}x | "
                             f"{'holds' if ratio >= 5 else 'fails'} |")
    else:
        lines.append("| planning head >= 5x faster than DiffusionDrive-style and 10-step flow matching | - | open |")
    for sc in SCENARIOS:
        m2, m3 = rows.get("meanfuser"), rows.get("m3_gmn_average")
        if m2 and m3:
            a, b = _mean(m2["scenarios"][sc], "episode_pdms"), _mean(m3["scenarios"][sc], "episode_pdms")
            lines.append(f"| M3 below M2, {sc} | M2 {a:.3f}, M3 {b:.3f} | {'holds' if b < a else 'fails'} |")
        else:
            lines.append(f"| M3 below M2, {sc} | - | open |")
    m0, m1 = rows.get("m0_gaussian_classifier"), rows.get("m1_gmn_classifier")
    for sc in SCENARIOS:
        if m0 and m1:
            a, b = m1["scenarios"][sc].get("share_min_l2_above_0.5m"), m0["scenarios"][sc].get("share_min_l2_above_0.5m")
            lines.append(f"| GMN covers at least as well as the standard Gaussian (share min-L2 > 0.5 m, M1 vs M0), {sc} | "
                         f"GMN {_pct(a)}, Gaussian {_pct(b)} | {'holds' if a <= b else 'fails'} |")
        else:
            lines.append(f"| GMN coverage >= standard Gaussian, {sc} | - | open |")
    return lines


def _validation(result: dict) -> str:
    scores = result.get("validation_scores")
    return " (" + ", ".join(f"{step} {score:.3f}" for step, score in sorted(scores.items())) + ")" if scores else ""


def setup_section(results: dict[str, dict]) -> list[str]:
    done = len([c for c in CELLS if c.name in results])
    return [
        f"Cells finished: {done} of {len(CELLS)} (`reports/benchmark/results.jsonl`; each cell's episode rows and pictures in "
        "`reports/benchmark/eval/<cell>/`).", "",
        "- Same for every learned method: the training set `data/demos_train` (100 highway + 100 merge demonstrator episodes, "
        "7,452 frames at 2 Hz, `bash recipes/record_demos.sh`), the budget "
        f"({BUDGET['steps']:,} steps at batch {BUDGET['batch_size']}, one `lerobot-train` run each), the scene encoder and "
        f"optimiser of this package's planners ({', '.join(f'{k} {v}' for k, v in SHARED_POLICY.items())}, AdamW, 200 warm-up steps, "
        "cosine decay over the run), training seed 1000 (seed repeats: 1001), checkpoint selection among the last 2 checkpoints "
        "on 10 validation episodes per scenario (seeds 1,000,000+), and 100 test episodes per scenario on seeds 2,000,000+ "
        "(the reference rows' seeds).",
        "- Each cell differs from MeanFuser only in the fields listed in `meanfuser_policy/benchmark/cells.py`. LeRobot's "
        "diffusion policy keeps its own defaults (ResNet-18 per frame, 2 observation steps, DDPM with 100 steps, lr 1e-4) except "
        "where this data and machine force a change: horizon 8 (each action is already a 4 s plan), one action executed per "
        "step, no ImageNet weights (offline), and a U-Net of 128-256-512 channels instead of 512-1024-2048 (the default took "
        "10.9 s per training step on 2 cores, 15 hours for the budget; 1.6 s at this width).",
        "- Budget: what 2 CPU cores finish, measured on the M0 cell: 47 minutes of training (0.56 s per step), 8 of "
        "checkpoint selection and 44 of test evaluation (most of it the privileged reference planner that EP compares against). The paper trains "
        "for 100 epochs of NAVSIM at batch 256 on GPUs; a GPU budget would allow the paper-sized "
        "widths (`PROFILE=gpu` of `recipes/train_meanfuser.sh`), several training seeds per row and more test episodes, which "
        "would narrow the intervals below (a 100-episode collision rate's 95 % interval spans about 9 points at 5 % and 19 at 50 %).",
        "- Reproducible to the bit: on a fresh machine, `bash recipes/record_demos.sh` re-recorded the same 7,452 + 745 frames "
        "and retraining the M0 cell gave a 5,000-step checkpoint with the same SHA-256 as the first run (dd704aae...), so an "
        "evaluation cut off on one machine resumes on another (its rows are stamped with the weights' hash and reused only "
        "for the same weights).",
        "- Speed rows are measured on the same machine in one process (`meanfuser_policy/benchmark/speed.py`), networks built "
        "from the cells' configs.",
        "- Checkpoints chosen on the validation seeds (step; in brackets each candidate's mean validation episode PDMS where the "
        "results line keeps it): " + (", ".join(
            f"{name} {r.get('checkpoint', '-')}{_validation(r)}" for name, r in results.items()) or "none yet") + ".",
    ]


def write_report(results_path: Path, reference_root: Path, bench_root: Path, out: Path) -> str:
    results = read_results(results_path)
    rows = {**read_reference(reference_root), **results}
    speed_file = bench_root / "speed_cpu.json"
    speed = json.loads(speed_file.read_text()) if speed_file.exists() else None
    names = ["reference", "demonstrator", "constant_velocity", *[c.name for c in CELLS if "main" in c.groups]]
    figures = bench_root / "figures"
    plot_pdms(rows, [n for n in names if n in rows], figures / "episode_pdms.png", LABELS | REFERENCE_ROWS)
    if speed:
        plot_speed_quality(rows, speed, figures / "speed_quality.png", LABELS)
    plot_sweep(rows, speed, figures / "sweeps.png")
    text = ["# Benchmark: MeanFuser against its baselines and ablations on highway-env (issue 5)", "",
            "Reproduce: `bash recipes/benchmark.sh` (resumable; `python -m meanfuser_policy.benchmark.runner --cells ...` for "
            "single cells). This file is written by `python -m meanfuser_policy.benchmark.report` from the measured rows.", "",
            "## Setup", "", *setup_section(results), "", "## Bars (issue 5)", "", *bars(rows, speed, results_path.parent / "eval"), "",
            "## Main table (test seeds, 100 episodes per scenario)", "",
            "ep. PDMS counts every 4 s window a full-length episode would have (a crash scores 0 for the rest); PDMS, EPDMS and "
            "their terms are window means of the episodes as driven: NC, DAC, TTC, C (comfort of the executed trajectory), EP; "
            "EPDMS adds LK (lane keeping), HC (comfort including the second before the window) and EC (two plans 0.5 s apart "
            "agree within NAVSIM's bounds). Intervals: 95 %.", ""]
    for sc in SCENARIOS:
        text += [f"### {sc}", "", *main_table(rows, sc, names), ""]
    text += ["![episode PDMS per method](benchmark/figures/episode_pdms.png)", "",
             "## Module ablation (paper Table 4)", "",
             "M2 is MeanFuser. Coverage: the share of plan-time scenes whose best proposal is more than 0.2 m / 0.5 m (mean "
             "position error over the 8 poses) from the demonstrator's plan from the same state; a single-plan method counts its "
             "plan as its one proposal (D = 0).", "",
             *proposal_table(rows, ["diffusiondrive", "transfuser", "m0_gaussian_classifier", "m1_gmn_classifier", "meanfuser",
                                    "m3_gmn_average", "meanfuser_residual_arm"]), "",
             "### Does the selector read its proposals?", "",
             "The selector run again on the same scene context with the proposals swapped, on held-out dataset frames "
             "(`meanfuser_policy/eval/selector_sensitivity.py`): each frame given the next frame's proposals (another "
             "scene), all proposals replaced by the first (one mode only), and proposals sampled from the same noise with 10 "
             "steps. Moves are mean pose distances over the 8 poses; a plan that stays put while its proposals move has "
             "been learned from the context alone.", "",
             *selector_table(bench_root), "",
             "### How often does the pick change?", "",
             "Consecutive plans (0.5 s apart) of validation episodes (`meanfuser_policy/eval/plan_consistency.py`): how "
             "often the most weighted proposal changes and how much the chosen plan's planned speed (4 s forward "
             "displacement / 4 s) changes; the check behind a low EC.", "",
             *consistency_table(bench_root), "",
             "## Number of GMN components and manual centres (paper Table 5)", "",
             *proposal_table(rows, ["gmn_k2", "meanfuser", "gmn_k16", "gmn_k32", "gmn_manual"]), "",
             "## Multimodality: with and without GMN (paper Table 3)", "",
             *proposal_table(rows, ["m0_gaussian_classifier", "m1_gmn_classifier", "meanfuser"], with_pdms=False), "",
             "Proposals of each GMN component in held-out scenes (MeanFuser cell's checkpoint, validation frames, components "
             "sorted from the slowest k-means centre to the fastest): ", "",
             "![GMN components](benchmark/multimodality/gmn_components.png)", "",
             "![GMN proposals](benchmark/multimodality/gmn_proposals.png)", "",
             "## Inference steps of flow matching and K", "", "![sweeps](benchmark/figures/sweeps.png)", "",
             "## Training seeds (spread)", "", *seeds_table(rows), "",
             "## Speed (paper Table 1)", "", *speed_section(bench_root)]
    if speed:
        text += ["![speed against quality](benchmark/figures/speed_quality.png)", ""]
    discussion = bench_root / "discussion.md"
    if discussion.exists():
        text += ["## Discussion", "", discussion.read_text().rstrip(), ""]
    out.write_text("\n".join(text) + "\n")
    return out.read_text()


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", type=Path, default=Path("reports/benchmark/results.jsonl"))
    p.add_argument("--reference", type=Path, default=Path("reports/eval"))
    p.add_argument("--bench", type=Path, default=Path("reports/benchmark"))
    p.add_argument("--out", type=Path, default=Path("reports/benchmark.md"))
    args = p.parse_args(argv)
    write_report(args.results, args.reference, args.bench, args.out)
    logger.info("wrote %s", args.out)


if __name__ == "__main__":
    main()
