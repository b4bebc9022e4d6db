"""BEV history (``bev_history_frames`` > 1): LeRobot loads it, the policy and the actor keep it online,
and each env's episode start resets its own history."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector

from meanfuser_policy import registry
from meanfuser_policy.eval.torchrl_env import make_env
from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig

from test_meanfuser_policy import batch, make_policy, small_config
from test_meanfuser_tensordict import observation, save_run

BEV = "observation.images.bev"


def history_batch(seed: int = 0) -> dict:
    """A training batch as LeRobot's loader gives it with ``observation_delta_indices = [-1, 0]``."""
    now, before = batch(seed), batch(seed + 1)
    return {key: torch.stack([before[key], now[key]], dim=1) if key.startswith("observation.") else now[key] for key in now}


def planned(policy, images: torch.Tensor, state: torch.Tensor, seed: int = 0) -> torch.Tensor:
    torch.manual_seed(seed)
    return policy.plan({BEV: images, "observation.state": state})["action"]


def test_the_config_asks_lerobot_for_the_history():
    assert small_config().observation_delta_indices is None
    assert small_config(bev_history_frames=3).observation_delta_indices == [-2, -1, 0]
    with pytest.raises(ValueError, match="bev_history_frames: expected >= 1, got 0"):
        small_config(bev_history_frames=0)
    assert MeanFuserConfig.__dataclass_fields__["bev_history_frames"].default == 1  # the paper: one frame


def test_the_policy_trains_on_stacked_frames_and_refuses_a_single_one():
    policy = make_policy(bev_history_frames=2)
    assert policy.model.encoder.backbone[0][0].in_channels == 6
    loss, parts = policy.forward(history_batch())
    assert torch.isfinite(loss) and "loss_map" in parts
    with pytest.raises(ValueError, match=r"bev_history_frames = 2 expects \(B, 2, 3, H, W\), got \(4, 3, 128, 64\)"):
        policy.forward(batch())


def test_select_action_keeps_the_last_frame_and_reset_forgets_it():
    policy = make_policy(bev_history_frames=2).eval()
    first, second = batch(0), batch(1)
    state = first["observation.state"]
    stack = lambda a, b: torch.stack([a[BEV], b[BEV]], dim=1)  # noqa: E731
    steps = []
    for frame in (first, second):
        torch.manual_seed(0)
        steps.append(policy.select_action({BEV: frame[BEV], "observation.state": state}))
    assert torch.allclose(steps[0], planned(policy, stack(first, first), state).reshape(-1, 24), atol=1e-5)
    assert torch.allclose(steps[1], planned(policy, stack(first, second), state).reshape(-1, 24), atol=1e-5)
    assert not torch.allclose(planned(policy, stack(second, second), state), planned(policy, stack(first, second), state))
    policy.reset()
    torch.manual_seed(0)
    again = policy.select_action({BEV: second[BEV], "observation.state": state})
    assert torch.allclose(again, planned(policy, stack(second, second), state).reshape(-1, 24), atol=1e-5)


def test_the_actor_resets_only_the_envs_whose_episode_starts(tmp_path):
    actor = registry.make_policy(str(save_run(make_policy(bev_history_frames=2), tmp_path)))
    assert "is_init" in actor.in_keys
    with pytest.raises(KeyError, match="InitTracker"):
        actor(observation((2,)))
    frames = [observation((2,)) for _ in range(2)]
    for td, init in zip(frames, ([True, True], [True, False])):
        td["is_init"] = torch.tensor(init)[:, None]
        torch.manual_seed(0)
        actor(td)
    images = [td[BEV].permute(0, 3, 1, 2).float() / 255 for td in frames]
    # env 0 started again (its history is its own frame), env 1 goes on (its history is step 1's frame)
    expected_history = torch.stack([images[1][0], images[0][1]])
    batch_ = actor.preprocessor({BEV: torch.stack([expected_history, images[1]], dim=1), "observation.state": frames[1]["observation.state"]})
    torch.manual_seed(0)
    assert torch.allclose(frames[1]["action"], actor.policy.plan(batch_)["action"], atol=1e-5)


def test_a_history_checkpoint_drives_in_a_torchrl_collector(tmp_path):
    actor = registry.make_policy(str(save_run(make_policy(bev_history_frames=2), tmp_path)))
    env = make_env("highway", {"duration": 2.0}, privileged=False, episode_seeds=[2_000_000])
    collector = Collector(env, actor, frames_per_batch=3, total_frames=3)
    out = next(iter(collector))
    collector.shutdown()
    assert out["action"].shape == (3, 8, 3) and torch.isfinite(out["action"]).all()


def test_env_history_restarts_only_the_flagged_envs():
    from meanfuser_policy.policy.history import EnvHistory

    history = EnvHistory(3)
    first = history(torch.tensor([[1.0], [10.0]]), torch.tensor([True, True]))
    assert first[:, :, 0].tolist() == [[1, 1, 1], [10, 10, 10]]  # an episode's first value stands in for the past
    second = history(torch.tensor([[2.0], [20.0]]), torch.tensor([False, False]))
    assert second[:, :, 0].tolist() == [[1, 1, 2], [10, 10, 20]]
    third = history(torch.tensor([[3.0], [5.0]]), torch.tensor([False, True]))  # env 1 starts a new episode
    assert third[:, :, 0].tolist() == [[1, 2, 3], [5, 5, 5]]
