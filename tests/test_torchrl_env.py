import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector
from torchrl.envs.utils import check_env_specs

from meanfuser_policy.envs.scenarios import SCENARIOS
from meanfuser_policy.eval.torchrl_env import INFO_KEYS, make_env


class ConstantVelocityPlan(torch.nn.Module):
    """Keeps the current speed straight ahead: plan (8, 3) from observation.state."""

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        x = state[..., 0:1] * torch.arange(1, 9, dtype=state.dtype) * 0.5
        return torch.stack([x, torch.zeros_like(x), torch.zeros_like(x)], dim=-1)


def constant_velocity_policy() -> TensorDictModule:
    return TensorDictModule(ConstantVelocityPlan(), in_keys=["observation.state"], out_keys=["action"])


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_check_env_specs_passes_for_every_scenario(scenario):
    check_env_specs(make_env(scenario, {"duration": 2.0}))


@pytest.mark.parametrize("workers", [1, 2])
def test_collector_carries_the_metric_inputs(workers):
    env = make_env("highway", {"duration": 2.0}, num_workers=workers)
    collector = Collector(env, constant_velocity_policy(), frames_per_batch=8, total_frames=8)
    batch = next(iter(collector))
    collector.shutdown()
    assert batch.numel() == 8
    for key in INFO_KEYS:
        assert ("next", key) in batch.keys(True)
    assert batch["next", "ego_pose"].shape[-2:] == (5, 3)
    assert batch["next", "step_count"].max() <= 4  # 2 s = 4 steps, then the StepCounter truncates
    assert batch["action"].shape[-2:] == (8, 3)
