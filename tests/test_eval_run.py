import json

import pytest
import torch

from meanfuser_policy.data.splits import split_seeds
from meanfuser_policy.eval.run import main


def test_evaluation_command_writes_episodes_summary_and_pictures_and_resumes(tmp_path):
    argv = ["--policy", "constant_velocity", "--scenarios", "highway", "--episodes", "2", "--workers", "1", "--duration", "2", "--out", str(tmp_path)]
    results = main(argv)
    rows = [json.loads(line) for line in (tmp_path / "highway.jsonl").read_text().splitlines()]
    assert [r["seed"] for r in rows] == split_seeds("test", 0, 2)  # the held-out seeds by default
    assert all(0.0 <= r["episode_pdms"] <= 1.0 and r["windows"] == 4 for r in rows)
    assert results["highway"]["episodes"] == 2 and "episode_pdms" in results["highway"]
    assert (tmp_path / "summary.md").read_text().startswith("## constant_velocity")
    assert (tmp_path / "highway_snapshots.png").stat().st_size > 0 and (tmp_path / "highway_rollout.gif").stat().st_size > 0
    main(argv)  # finished episodes are not run again
    assert len((tmp_path / "highway.jsonl").read_text().splitlines()) == 2


class FanOfPlans(torch.nn.Module):
    """Three constant-speed proposals: own lane and 3.5 m to each side; the chosen plan is the middle one."""

    def forward(self, state):
        t = torch.arange(1, 9, dtype=state.dtype) * 0.5
        x = state[..., 0:1] * t
        proposals = torch.stack([torch.stack([x, torch.full_like(x, dy), torch.zeros_like(x)], -1) for dy in (-3.5, 0.0, 3.5)], -3)
        return proposals[..., 1, :, :], proposals


def test_proposal_metrics_are_reported_for_policies_with_proposals(tmp_path):
    from tensordict.nn import TensorDictModule

    from meanfuser_policy import registry

    registry.register_policy(
        "test_fan", lambda: TensorDictModule(FanOfPlans(), in_keys=["observation.state"], out_keys=["action", ("planner", "proposals")]),
        overwrite=True,
    )
    results = main(["--policy", "test_fan", "--scenarios", "highway", "--episodes", "1", "--workers", "1", "--duration", "1", "--out", str(tmp_path)])
    summary = results["highway"]
    assert summary["mean_diversity"]["mean"] > 0.5  # three boxes 3.5 m apart barely overlap
    assert summary["scenes_all_proposals_off_road"] == 0
    assert 0.0 <= summary["share_min_l2_above_0.5m"] <= 1.0


def test_coverage_of_a_single_plan_planner_counts_its_plan_as_its_one_proposal(tmp_path):
    from meanfuser_policy.eval.run import evaluate_scenario

    seeds = split_seeds("test", 0, 1)
    env_config = {"duration": 1}
    rows = evaluate_scenario("constant_velocity", "highway", seeds, split_seeds("test", 1, 2), tmp_path / "plain", env_config=env_config)
    assert "min_l2_per_step" not in rows[0]  # no proposals, no coverage asked: the demonstrator is not run
    rows = evaluate_scenario("constant_velocity", "highway", seeds, split_seeds("test", 1, 2), tmp_path / "cov", env_config=env_config,
                             coverage=True)
    assert rows[0]["mean_diversity"] == 0.0  # one plan has no diversity
    assert len(rows[0]["min_l2_per_step"]) == 2  # one per plan: 1 s at 2 Hz
    assert all(x >= 0.0 for x in rows[0]["min_l2_per_step"])


class NoisySpeed(torch.nn.Module):
    """A constant-velocity plan whose speed is scaled by a random factor drawn from torch's global RNG."""

    def forward(self, state):
        t = torch.arange(1, 9, dtype=state.dtype) * 0.5
        x = (state[..., 0:1] * (1 + 0.3 * torch.randn_like(state[..., 0:1]))) * t
        return torch.stack([x, torch.zeros_like(x), torch.zeros_like(x)], -1)


def test_a_stochastic_policy_drives_the_same_episodes_on_every_run(tmp_path):
    from tensordict.nn import TensorDictModule

    from meanfuser_policy import registry
    from meanfuser_policy.eval.run import evaluate_scenario

    registry.register_policy("test_noisy", lambda: TensorDictModule(NoisySpeed(), in_keys=["observation.state"], out_keys=["action"]),
                             overwrite=True)
    seeds, spare = split_seeds("test", 0, 1), split_seeds("test", 1, 2)
    runs = []
    for name in ("a", "b"):
        torch.rand(7)  # the caller's RNG state differs between the runs
        runs.append(evaluate_scenario("test_noisy", "highway", seeds, spare, tmp_path / name, env_config={"duration": 3}))
    assert runs[0][0]["distance"] == runs[1][0]["distance"] and runs[0][0]["episode_pdms"] == runs[1][0]["episode_pdms"]


def test_finished_rows_are_reused_only_for_the_same_policy_and_settings(tmp_path):
    from meanfuser_policy.eval.run import evaluate_scenario

    seeds, spare = split_seeds("test", 0, 1), split_seeds("test", 1, 2)
    evaluate_scenario("constant_velocity", "highway", seeds, spare, tmp_path, env_config={"duration": 1})
    with pytest.raises(ValueError, match="'constant_velocity'.*not 'reference'"):
        evaluate_scenario("reference", "highway", seeds, spare, tmp_path, env_config={"duration": 1})
    with pytest.raises(ValueError, match="coverage = False"):
        evaluate_scenario("constant_velocity", "highway", seeds, spare, tmp_path, env_config={"duration": 1}, coverage=True)
    rows = evaluate_scenario("constant_velocity", "highway", seeds, spare, tmp_path, env_config={"duration": 1})
    assert len(rows) == 1  # same policy and settings: the row is reused, nothing reruns


def test_summary_intervals_respect_score_bounds_and_rates_use_wilson():
    from meanfuser_policy.eval.summary import summarize

    rows = [{"seed": i, "episode_pdms": v, "collision": v < 0.5, "mean_speed": 20.0 + v} for i, v in enumerate([1.0, 1.0, 0.0])]
    s = summarize(rows)
    assert s["episode_pdms"]["mean"] == pytest.approx(2 / 3)
    assert 0.0 <= s["episode_pdms"]["low"] and s["episode_pdms"]["high"] <= 1.0
    assert s["collision"]["mean"] == pytest.approx(1 / 3) and 0.0 < s["collision"]["low"] < 1 / 3 < s["collision"]["high"] < 1.0


def test_a_cut_off_last_result_line_is_dropped_and_rerun(tmp_path):
    from meanfuser_policy.eval.run import _read_rows

    path = tmp_path / "highway.jsonl"
    path.write_text('{"seed": 1, "episode_pdms": 0.9}\n{"seed": 2, "episode_pd')
    assert _read_rows(path) == [{"seed": 1, "episode_pdms": 0.9}]
    assert path.read_text() == '{"seed": 1, "episode_pdms": 0.9}\n'
    path.write_text('{"seed": 1\n{"seed": 2}\n')
    with pytest.raises(ValueError, match="line 1 is not JSON"):
        _read_rows(path)


def test_seeded_noise_repeats_the_draws_and_gives_the_caller_its_own_rng_back():
    import torch

    from meanfuser_policy.eval.policies import seeded_noise

    torch.manual_seed(123)
    expected_next = torch.rand(3)
    torch.manual_seed(123)
    with seeded_noise(7):
        first = torch.randn(4)
    with seeded_noise(7):
        again = torch.randn(4)
    assert torch.equal(first, again)
    assert torch.equal(torch.rand(3), expected_next)  # the block did not consume the caller's stream
