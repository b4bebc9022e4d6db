"""The TensorDict face of MeanFuser and the registry's checkpoint entries, in a TorchRL collector."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector

from meanfuser_policy import registry
from meanfuser_policy.eval.torchrl_env import make_env
from meanfuser_policy.policy.tensordict_module import PlannerActor

from test_meanfuser_policy import make_policy


def save_run(policy, run):
    """Save ``policy`` with its processors as a LeRobot run's last checkpoint under ``run``; returns ``run``."""
    from lerobot.policies.factory import make_pre_post_processors

    stats = {
        "observation.images.bev": {"mean": torch.full((3, 1, 1), 0.5), "std": torch.full((3, 1, 1), 0.25)},
        "observation.state": {"mean": torch.zeros(7), "std": torch.ones(7)},
    }
    pre, post = make_pre_post_processors(policy.config, dataset_stats=stats)
    path = run / "checkpoints" / "last" / "pretrained_model"
    for part in (policy, pre, post):
        part.save_pretrained(path)
    return run


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    return save_run(make_policy(), tmp_path_factory.mktemp("run"))


def observation(batch=()):
    return TensorDict(
        {"observation.images.bev": torch.randint(0, 255, (*batch, 128, 64, 3), dtype=torch.uint8),
         "observation.state": torch.tensor([20.0, 0, 0, 0, 1, 0, 0]).expand(*batch, 7).clone()},
        batch_size=batch,
    )


def test_actor_writes_plan_proposals_and_weights(checkpoint):
    actor = registry.make_policy(str(checkpoint))  # a run directory resolves to checkpoints/last
    assert isinstance(actor, PlannerActor)
    out = actor(observation())
    assert out["action"].shape == (8, 3) and out["planner", "proposals"].shape == (4, 8, 3) and out["planner", "weights"].shape == (4,)
    out = actor(observation((3,)))
    assert out["action"].shape == (3, 8, 3) and out["planner", "proposals"].shape == (3, 4, 8, 3)


def test_actor_names_a_nan_observation(checkpoint):
    actor = registry.make_policy(str(checkpoint))
    td = observation()
    td["observation.state"][0] = float("nan")
    with pytest.raises(ValueError, match="observation 'observation.state'.*nan"):
        actor(td)


def test_named_checkpoints_and_missing_locations(checkpoint):
    registry.register_checkpoint("test-meanfuser", checkpoint, overwrite=True)
    assert "test-meanfuser" in registry.list_policies() and "meanfuser" in registry.list_policies()
    assert isinstance(registry.make_policy("test-meanfuser"), PlannerActor)
    with pytest.raises(FileNotFoundError, match="no config.json"):
        registry.resolve_checkpoint(checkpoint / "checkpoints")
    with pytest.raises(FileNotFoundError, match="local cache"):
        registry.resolve_checkpoint("nobody/no-such-meanfuser")


def test_actor_drives_in_a_torchrl_collector(checkpoint):
    actor = registry.make_policy(str(checkpoint))
    env = make_env("highway", {"duration": 2.0}, privileged=False, episode_seeds=[2_000_000])
    collector = Collector(env, actor, frames_per_batch=2, total_frames=2)
    batch = next(iter(collector))
    collector.shutdown()
    assert batch["action"].shape == (2, 8, 3) and batch["planner", "proposals"].shape == (2, 4, 8, 3)
    assert torch.isfinite(batch["next", "observation.state"]).all()


def test_checkpoint_selection_uses_validation_seeds(checkpoint, tmp_path):
    import shutil

    from meanfuser_policy.data.splits import split_of_seed
    from meanfuser_policy.eval.select_checkpoint import select

    run = tmp_path / "run"
    for step in ("000001", "000002"):
        shutil.copytree(checkpoint / "checkpoints" / "last" / "pretrained_model", run / "checkpoints" / step / "pretrained_model")
    decision = select(run, ["highway"], episodes=1, workers=1, duration=1.0)
    assert decision["best"] in ("000001", "000002") and (run / "best" / "model.safetensors").exists()
    rows = (run / "selection" / "000001" / "highway.jsonl").read_text().splitlines()
    assert all(split_of_seed(__import__("json").loads(r)["seed"]) == "val" for r in rows)


def test_the_shipped_checkpoint_loads_by_name_and_plans():
    actor = registry.make_policy("meanfuser")
    assert registry.resolve_checkpoint(registry.DEFAULT_CHECKPOINT) == registry.DEFAULT_CHECKPOINT
    assert actor.policy.config.bev_history_frames == 2 and "is_init" in actor.in_keys  # the recipe's BEV history
    torch.manual_seed(0)
    td = observation((2,))
    td["is_init"] = torch.ones(2, 1, dtype=torch.bool)
    out = actor(td)
    k = actor.policy.config.num_proposals
    assert out["action"].shape == (2, 8, 3) and out["planner", "proposals"].shape == (2, k, 8, 3)
    assert bool(actor.policy.model.prior.fitted) and torch.isfinite(out["action"]).all()
    assert out["action"][..., -1, 0].min() > 0  # it drives forward


def test_overrides_change_a_checkpoint_at_load_time(checkpoint):
    from meanfuser_policy.eval.run import parse_overrides

    assert parse_overrides(["num_inference_steps=5", "selector=average"]) == {"num_inference_steps": 5, "selector": "average"}
    one, three = registry.make_policy(str(checkpoint)), registry.make_policy(str(checkpoint), overrides={"num_inference_steps": 3})
    assert three.policy.config.num_inference_steps == 3 and one.policy.config.num_inference_steps == 1
    td = observation()
    plans = []
    for actor in (one, three):
        torch.manual_seed(0)
        plans.append(actor(td.clone())["planner", "proposals"])
    assert not torch.allclose(plans[0], plans[1])  # the same noise, sampled in 1 and in 3 steps
    with pytest.raises(ValueError, match=r"\['nope'\] are not fields of MeanFuserConfig"):
        registry.make_policy(str(checkpoint), overrides={"nope": 1})
    with pytest.raises(ValueError, match="num_inference_steps: expected >= 1, got 0"):
        registry.make_policy(str(checkpoint), overrides={"num_inference_steps": 0})
