import json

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
