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
        (["--scenario-config", "[4]"], "--scenario-config: expected a JSON object"),
    ],
)
def test_bad_arguments_get_a_clear_error(tmp_path, argv, message):
    with pytest.raises(SystemExit, match=message):
        main(["--root", str(tmp_path / "x"), *argv])


def test_split_seed_ranges_are_disjoint():
    assert split_of_seed(split_seeds("val", 0, 1)[0]) == "val"
    assert not set(split_seeds("train", 0, 100)) & set(split_seeds("test", 0, 100))


def test_lerobot_training_dataloader_reads_it_with_delta_timestamps(tiny):
    from lerobot.configs.default import DatasetConfig
    from lerobot.configs.train import TrainPipelineConfig
    from lerobot.datasets.factory import make_dataset
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig

    cfg = TrainPipelineConfig(dataset=DatasetConfig(repo_id="local/tiny", root=str(tiny)), policy=DiffusionConfig(push_to_hub=False, device="cpu"))
    ds = make_dataset(cfg)
    batch = next(iter(torch.utils.data.DataLoader(ds, batch_size=2)))
    assert batch["observation.state"].shape[:2] == (2, cfg.policy.n_obs_steps)
    assert batch["action"].shape[-1] == 24
    # The semantic label travels in the batch (LeRobot's processors keep observation.* keys only).
    assert "observation.bev_semantic" in batch


def real_frame(episode) -> dict:
    frame = episode.frames[0]
    return {
        "observation.images.bev": frame["observation.images.bev"], "observation.state": frame["observation.state"],
        "observation.bev_semantic": frame["observation.bev_semantic"], "action": frame["action"],
        "meta.seed": np.array([episode.seed]), "meta.style": episode.style.as_array(), "meta.perturbed": np.array([0]),
    }


def test_interrupted_run_keeps_the_finished_episodes_and_resumes(tmp_path, monkeypatch):
    import meanfuser_policy.data.record as rec

    root = tmp_path / "interrupted"
    real_write = rec._write_episode
    calls = []

    def write_then_interrupt(dataset, episode):
        if calls:  # the second episode is interrupted half-written
            dataset.add_frame({**real_frame(episode), "task": episode.scenario})
            raise KeyboardInterrupt
        calls.append(episode.seed)
        real_write(dataset, episode)

    monkeypatch.setattr(rec, "_write_episode", write_then_interrupt)
    record(root, "local/interrupted", ["highway"], episodes=3, env_config=ENV)
    assert load(root).num_episodes == 1 and len(load(root)) == 3  # finalized, readable, no half episode
    monkeypatch.setattr(rec, "_write_episode", real_write)
    record(root, "local/interrupted", ["highway"], episodes=3, env_config=ENV, resume=True)
    assert load(root).num_episodes == 3
    assert [m["seed"] for m in read_episode_metadata(root)] == [0, 1, 2]


def test_two_workers_write_the_same_data_as_one(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    record(one, "local/one", ["highway"], episodes=2, env_config=ENV, workers=1)
    record(two, "local/two", ["highway"], episodes=2, env_config=ENV, workers=2)
    a, b = load(one), load(two)
    assert len(a) == len(b)
    for i in range(len(a)):
        torch.testing.assert_close(a[i]["action"], b[i]["action"], rtol=0, atol=0)
        torch.testing.assert_close(a[i]["observation.images.bev"], b[i]["observation.images.bev"], rtol=0, atol=0)


def test_hard_kill_keeps_the_flushed_episodes_readable_and_resumable(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    root = tmp_path / "killed"
    argv = [sys.executable, "-m", "meanfuser_policy.data.record", "--root", str(root), "--episodes", "6", "--duration", "5"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    deadline = time.time() + 120
    while not (root / "meta" / "episodes").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.3)  # somewhere inside the next episode
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    survived = load(root).num_episodes
    assert 1 <= survived <= 6
    record(root, "local/killed", ["highway"], episodes=6, env_config={"duration": 5.0}, resume=True)
    assert load(root).num_episodes == 6
    assert [m["seed"] for m in read_episode_metadata(root)] == list(range(6))
