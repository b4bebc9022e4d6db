"""The benchmark's cells are a fair comparison: known policy types, valid fields, one shared budget."""

import dataclasses
from pathlib import Path

from lerobot.configs import PreTrainedConfig

import lerobot_policy_meanfuser  # noqa: F401  (registers the policy types)
from meanfuser_policy.benchmark.cells import CELLS, SHARED_POLICY
from meanfuser_policy.benchmark.runner import finished_cells, train_command


def test_every_cell_builds_a_valid_config_of_a_registered_type():
    names = [c.name for c in CELLS]
    assert len(names) == len(set(names))
    for i, c in enumerate(CELLS):
        if c.trained_by is not None:  # evaluation-only: the run it reuses comes earlier
            assert c.trained_by in names[:i] and not c.policy
            source = next(s for s in CELLS if s.name == c.trained_by)
            config_cls = PreTrainedConfig.get_choice_class(source.policy_type)
            config_cls(**{**SHARED_POLICY, **source.policy, **c.eval_overrides})
            continue
        config_cls = PreTrainedConfig.get_choice_class(c.policy_type)
        assert set(c.policy) <= {f.name for f in dataclasses.fields(config_cls)}, c.name
        config_cls(**{**(SHARED_POLICY if c.shared else {}), **c.policy})  # validates


def test_the_train_command_carries_the_shared_budget_and_the_cell_fields():
    m0 = next(c for c in CELLS if c.name == "m0_gaussian_classifier")
    command = train_command(m0, Path("out/m0"), Path("data/demos_train"), steps=5000, batch_size=32)
    assert "--policy.type=meanfuser" in command and "--steps=5000" in command and "--batch_size=32" in command
    assert "--policy.prior=gaussian" in command and "--policy.selector=classifier" in command
    assert "--policy.bev_history_frames=2" in command and "--save_freq=1250" in command
    fm = next(c for c in CELLS if c.name == "flow_matching_n1")
    assert "--policy.sampler_mean_velocity=false" in train_command(fm, Path("o"), Path("d"), 10, 2)
    diffusion = train_command(next(c for c in CELLS if c.name == "lerobot_diffusion"), Path("o"), Path("d"), 10, 2)
    assert "--policy.type=diffusion" in diffusion and "--policy.pretrained_backbone_weights=null" in diffusion
    assert not any("bev_history_frames" in a or "scheduler_decay_steps" in a for a in diffusion)  # its own defaults


def test_finished_cells_are_read_back(tmp_path):
    path = tmp_path / "results.jsonl"
    assert finished_cells(path) == set()
    path.write_text('{"cell": "meanfuser"}\n{"cell": "transfuser"}\n')
    assert finished_cells(path) == {"meanfuser", "transfuser"}


def test_every_cell_is_labelled_and_its_proposal_count_is_what_its_config_samples():
    by_name = {c.name: c for c in CELLS}
    for c in CELLS:
        assert c.label, c.name
        source = by_name[c.run_name]
        config = PreTrainedConfig.get_choice_class(source.policy_type)(**{**(SHARED_POLICY if c.shared else {}), **source.policy})
        sampled = getattr(config, "num_proposals", getattr(config, "num_anchors", 1))
        assert c.proposals == sampled, c.name


def test_selector_sensitivity_is_measured_once_per_trained_meanfuser_family_cell(tmp_path, monkeypatch):
    import argparse
    import json

    from meanfuser_policy.benchmark import runner

    calls = []
    monkeypatch.setattr(runner.selector_sensitivity, "main", lambda argv: calls.append(argv))
    args = argparse.Namespace(eval_root=tmp_path / "eval", runs=Path("runs"), val_data=Path("val"))
    (tmp_path / "selector_sensitivity.jsonl").write_text(json.dumps({"checkpoint": "runs/meanfuser/best"}) + "\n")
    runner.measure_selectors(args, {"meanfuser", "m1_gmn_classifier", "transfuser", "flow_matching_n10", "lerobot_diffusion"})
    # measured already, not MeanFuser's type, evaluation-only and external cells are left out
    assert len(calls) == 1 and calls[0][:3] == ["--policy", "runs/m1_gmn_classifier/best", "--dataset"]
    runner.measure_selectors(args, {"transfuser"})
    assert len(calls) == 1


def test_plan_consistency_is_measured_once_per_trained_cell_whose_checkpoint_is_here(tmp_path, monkeypatch):
    import argparse
    import json

    from meanfuser_policy.benchmark import runner

    calls = []
    monkeypatch.setattr(runner.plan_consistency, "main", lambda argv: calls.append(argv))
    runs = tmp_path / "runs"
    for name in ("meanfuser", "m1_gmn_classifier", "transfuser", "flow_matching_n1"):
        (runs / name / "best").mkdir(parents=True)  # diffusiondrive's checkpoint is not on this machine
    args = argparse.Namespace(eval_root=tmp_path / "eval", runs=runs)
    (tmp_path / "plan_consistency.jsonl").write_text(
        json.dumps({"policy": str(runs / "meanfuser" / "best"), "scenario": "highway", "seed": 1}) + "\n")
    runner.measure_plan_consistency(args, {"meanfuser", "m1_gmn_classifier", "transfuser", "diffusiondrive", "flow_matching_n10"})
    # measured already, no checkpoint here and evaluation-only cells are left out
    assert [argv[1] for argv in calls] == [str(runs / "transfuser" / "best"), str(runs / "m1_gmn_classifier" / "best")]
