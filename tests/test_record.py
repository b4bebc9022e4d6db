import json

import numpy as np
import pytest
import torch

from meanfuser_policy.data.episodes import PerturbationConfig
from meanfuser_policy.data.record import main, read_episode_metadata, record
from meanfuser_policy.data.splits import split_of_seed, split_seeds

ENV = {"duration": 5.0}  # 10 steps -> 3 frames with a full 4 s future


def load(root):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset(f"local/{root.name}", root=root)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds") / "tiny"
    record(root, "local/tiny", ["highway", "merge"], episodes=1, env_config=ENV, perturbation=PerturbationConfig(prob=0.3))
    return root


def test_recorded_dataset_loads_offline_with_the_contract_shapes(tiny):
    ds = load(tiny)
    assert ds.num_episodes == 2 and len(ds) == 6
    batch = next(iter(torch.utils.data.DataLoader(ds, batch_size=6)))
    assert batch["observation.images.bev"].shape == (6, 3, 128, 64)
    assert batch["observation.images.bev"].dtype == torch.float32 and batch["observation.images.bev"].max() <= 1.0
    assert batch["observation.state"].shape == (6, 7) and batch["observation.state"].dtype == torch.float32
    assert batch["observation.bev_semantic"].shape == (6, 128, 64)
    assert batch["action"].shape == (6, 24) and batch["action"].dtype == torch.float32
    assert set(batch["task"]) == {"highway", "merge"}
    plans = batch["action"].reshape(6, 8, 3)
    assert (plans[:, 1:, 0] > plans[:, :-1, 0]).all()  # driving forward


def test_episode_metadata_is_written_per_episode(tiny):
    meta = read_episode_metadata(tiny)
    assert [(m["scenario"], m["seed"], m["split"]) for m in meta] == [("highway", 0, "train"), ("merge", 0, "train")]
    assert set(meta[0]["style"]) >= {"desired_speed", "time_headway", "politeness"}
    assert meta[0]["frames"] == 3 and meta[0]["steps"] == 10


def test_same_arguments_give_identical_data(tiny, tmp_path):
    again = tmp_path / "again"
    record(again, "local/again", ["highway", "merge"], episodes=1, env_config=ENV, perturbation=PerturbationConfig(prob=0.3))
    a, b = load(tiny), load(again)
    for i in range(len(a)):
        for key in ("observation.images.bev", "observation.state", "observation.bev_semantic", "action", "meta.perturbed"):
            torch.testing.assert_close(a[i][key], b[i][key], rtol=0, atol=0)


def test_refuses_an_existing_dataset_and_resumes_the_missing_episodes(tiny, tmp_path):
    with pytest.raises(SystemExit, match="already exists"):
        main(["--root", str(tiny), "--episodes", "1"])
    root = tmp_path / "resumable"
    record(root, "local/resumable", ["highway"], episodes=1, env_config=ENV)
    summary = record(root, "local/resumable", ["highway"], episodes=2, env_config=ENV, resume=True)
    assert summary["episodes"] == 1  # seed 0 was there already
    assert load(root).num_episodes == 2
    assert [m["seed"] for m in read_episode_metadata(root)] == [0, 1]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scenarios", "parking"], "--scenarios: got 'parking'"),
        (["--split", "holdout"], "split: got 'holdout'"),
        (["--episodes", "0"], "--episodes: expected >= 1"),
        (["--perturb-prob", "2"], "perturb_prob: expected a probability"),
    ],
)
def test_bad_arguments_get_a_clear_error(tmp_path, argv, message):
    with pytest.raises(SystemExit, match=message):
        main(["--root", str(tmp_path / "x"), *argv])


def test_split_seed_ranges_are_disjoint():
    assert split_of_seed(split_seeds("val", 0, 1)[0]) == "val"
    assert not set(split_seeds("train", 0, 100)) & set(split_seeds("test", 0, 100))
