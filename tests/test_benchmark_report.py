"""The benchmark report reads every number from the results and judges issue 5's bars from them."""

import json

from meanfuser_policy.benchmark import report


def summary(pdms: float, collision: float = 0.0, coverage_05: float = 0.5, diversity: float = 0.8) -> dict:
    stat = lambda m: {"mean": m, "low": m - 0.01, "high": m + 0.01}  # noqa: E731
    s = {"episodes": 100, "episode_pdms": stat(pdms), "mean_pdms": stat(pdms), "collision": stat(collision),
         "off_road": stat(0.0), "mean_speed": stat(20.0), "mean_diversity": stat(diversity), "mean_m_dp": stat(diversity * pdms),
         "share_min_l2_above_0.2m": 0.9, "share_min_l2_above_0.5m": coverage_05, "scenes_all_proposals_off_road": 0}
    for key in ("mean_nc", "mean_dac", "mean_ttc", "mean_c", "mean_ep", "mean_epdms"):
        s[key] = stat(0.99)
    return s


def write_results(path, cells: dict[str, dict]) -> None:
    path.write_text("".join(json.dumps({"cell": name, "scenarios": {"highway": s, "merge": s}}) + "\n" for name, s in cells.items()))


def test_report_tables_and_bars_come_from_the_results(tmp_path):
    bench = tmp_path / "benchmark"
    bench.mkdir()
    write_results(bench / "results.jsonl", {
        "meanfuser": summary(0.94, 0.05, coverage_05=0.70),
        "transfuser": summary(0.95, 0.02, diversity=0.0),  # beats MeanFuser: the bar must say so
        "m3_gmn_average": summary(0.80, 0.20),
        "m0_gaussian_classifier": summary(0.90, coverage_05=0.60),  # the Gaussian covers better here
        "m1_gmn_classifier": summary(0.91, coverage_05=0.75),
    })
    (bench / "speed_cpu.json").write_text(json.dumps({"meta": {}, "rows": [
        {"method": "meanfuser", "head_b1_ms": 2.0, "head_b1_ratio": 1.0},
        {"method": "diffusiondrive", "head_b1_ms": 12.0, "head_b1_ratio": 6.0},
        {"method": "flow_matching_n10", "head_b1_ms": 6.0, "head_b1_ratio": 3.0}]}))
    (bench / "speed_cpu.md").write_text("speed table\n")
    (bench / "discussion.md").write_text("Hand-written reading.\n")
    (bench / "selector_sensitivity.jsonl").write_text(json.dumps({
        "checkpoint": "outputs/benchmark/meanfuser/best", "selector": "arm", "other_scene_proposal_move": 3.1,
        "other_scene_plan_move": 0.021, "all_first_proposal_move": 2.8, "all_first_plan_move": 0.019,
        "plan_error": 0.8, "best_proposal_error": 0.59}) + "\n")
    (bench / "plan_consistency.jsonl").write_text("".join(json.dumps({
        "policy": "outputs/benchmark/m0_gaussian_classifier/best", "scenario": "highway", "seed": seed, "steps": 60,
        "pick_changes": picks, "mean_speed_change": 0.5}) + "\n" for seed, picks in ((1_000_001, 55), (1_000_000, 53))))
    ref = tmp_path / "eval" / "reference"
    ref.mkdir(parents=True)
    (ref / "summary.json").write_text(json.dumps({"scenarios": {"highway": summary(0.984), "merge": summary(0.983)}}))
    text = report.write_report(bench / "results.jsonl", tmp_path / "eval", bench, tmp_path / "benchmark.md")

    assert "| reference planner | 0.984 [0.974, 0.994]" in text
    assert "| TransFuser-style (MLP regression) | 0.950 [0.940, 0.960]" in text
    assert "| DiffusionDrive-style (20 anchors, 2 DDIM steps) | not run yet |" in text
    assert "fails: transfuser higher" in text
    assert "DiffusionDrive-style head, batch 1, CPU | 6.00x | holds |" in text
    assert "10-step flow matching head, batch 1, CPU | 3.00x | fails |" in text
    assert "| M3 below M2, highway | M2 0.940, M3 0.800 | holds |" in text
    assert "| GMN covers at least as well as the standard Gaussian (share min-L2 > 0.5 m, M1 vs M0), merge | GMN 75.0 %, Gaussian 60.0 % | fails |" in text
    assert "Hand-written reading." in text
    assert "| MeanFuser (GMN + MeanFlow N=1 + ARM) = M2 | arm | 3.10 / 0.021 | 2.80 / 0.019 | - | 0.80 | 0.59 |" in text
    assert "| M0: Gaussian + classifier | highway | 2 | 53 of 59, 55 of 59 | 0.50, 0.50 |" in text  # in seed order
    assert (bench / "figures" / "episode_pdms.png").stat().st_size > 0
    assert (bench / "figures" / "speed_quality.png").stat().st_size > 0


def test_report_without_any_cell_still_renders(tmp_path):
    text = report.write_report(tmp_path / "none.jsonl", tmp_path / "eval", tmp_path, tmp_path / "benchmark.md")
    assert "Cells finished: 0 of" in text and "| open |" in text
    assert "not measured yet: `python -m meanfuser_policy.eval.selector_sensitivity" in text
    assert "not measured yet: `python -m meanfuser_policy.eval.plan_consistency" in text


def test_pdms_bar_judges_rows_with_a_seed_repeat_by_their_seeds_mean(tmp_path):
    write_results(tmp_path / "results.jsonl", {
        "meanfuser": summary(0.94), "meanfuser_seed2": summary(0.92),
        "flow_matching_n1": summary(0.90), "flow_matching_n1_seed2": summary(0.98),  # alone, seed 2 would look far ahead
    })
    text = report.write_report(tmp_path / "results.jsonl", tmp_path / "eval", tmp_path, tmp_path / "benchmark.md")
    assert "MeanFuser 0.930, mean of 2 training seeds; best other 0.940 (flow_matching_n1, mean of 2 training seeds)" in text
    assert "fails: flow_matching_n1 higher (by less than the half range between flow_matching_n1's training seeds, 0.040)" in text


def test_paired_difference_averages_a_rows_training_seeds_per_test_seed(tmp_path):
    for name, values in (("a", {1: 0.9, 2: 0.8}), ("a_seed2", {1: 0.7, 2: 0.6, 3: 0.5}), ("b", {1: 0.5, 2: 0.5, 3: 0.5})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "merge.jsonl").write_text("".join(json.dumps({"seed": s, "episode_pdms": v}) + "\n" for s, v in values.items()))
    mean, low, high, n = report.paired_difference(tmp_path, ["a", "a_seed2"], "b", "merge")
    assert n == 2 and abs(mean - 0.25) < 1e-9  # seed 1: 0.8 - 0.5, seed 2: 0.7 - 0.5; seed 3 lacks run "a"


def test_paired_difference_matches_seeds_both_cells_drove(tmp_path):
    for name, values in (("a", {1: 0.9, 2: 0.8, 3: 0.7}), ("b", {1: 0.8, 2: 0.7, 4: 0.1})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "merge.jsonl").write_text("".join(json.dumps({"seed": s, "episode_pdms": v}) + "\n" for s, v in values.items()))
    mean, low, high, n = report.paired_difference(tmp_path, "a", "b", "merge")
    assert n == 2 and abs(mean - 0.1) < 1e-9 and abs(high - low) < 1e-9  # seeds 1 and 2 only, both +0.1
    assert report.paired_difference(tmp_path, "a", "missing", "merge") is None


def test_setup_names_each_cells_checkpoint_with_the_validation_scores_it_was_chosen_by(tmp_path):
    from meanfuser_policy.benchmark.runner import validation_scores

    decision = {"best": "005000", "checkpoints": {
        "003750": {"scenarios": {}, "score": 0.84337}, "005000": {"scenarios": {}, "score": 0.90324}}}
    lines = [{"cell": "m1_gmn_classifier", "checkpoint": "005000", "validation_scores": validation_scores(decision),
              "scenarios": {"highway": summary(0.88), "merge": summary(0.91)}},
             {"cell": "meanfuser", "checkpoint": "005000", "scenarios": {"highway": summary(0.94), "merge": summary(0.98)}}]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(line) + "\n" for line in lines))
    text = report.write_report(tmp_path / "results.jsonl", tmp_path / "eval", tmp_path, tmp_path / "benchmark.md")
    assert "m1_gmn_classifier 005000 (003750 0.843, 005000 0.903), meanfuser 005000." in text
