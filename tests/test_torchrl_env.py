import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs.utils import check_env_specs

from meanfuser_policy.envs.scenarios import SCENARIOS
from meanfuser_policy.eval.policies import constant_velocity_policy, reference_policy, validate_policy_output
from meanfuser_policy.eval.privileged import REFERENCE_PROGRESS
from meanfuser_policy.eval.torchrl_env import INFO_KEYS, make_env


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_check_env_specs_passes_for_every_scenario(scenario):
    check_env_specs(make_env(scenario, {"duration": 1.0}))


@pytest.mark.parametrize("workers", [1, 2])
def test_collector_carries_the_metric_inputs(workers):
    env = make_env("highway", {"duration": 2.0}, num_workers=workers, privileged=False)
    collector = Collector(env, constant_velocity_policy(), frames_per_batch=8, total_frames=8)
    batch = next(iter(collector))
    collector.shutdown()
    assert batch.numel() == 8
    for key in INFO_KEYS:
        assert ("next", key) in batch.keys(True)
    assert batch["next", "ego_pose"].shape[-2:] == (5, 3)
    assert batch["next", "step_count"].max() <= 4  # 2 s = 4 steps, then the StepCounter truncates
    assert batch["action"].shape[-2:] == (8, 3)


def test_reference_policy_follows_the_privileged_plan_without_crashing():
    env = make_env("highway", {"duration": 3.0})
    rollout = env.rollout(6, reference_policy())
    assert not rollout["next", "crashed"].any()
    assert (rollout["next", REFERENCE_PROGRESS] > 30.0).all()  # about 4 s at highway speed


@pytest.mark.parametrize(
    "td, message",
    [
        (TensorDict({"action": torch.zeros(8, 2)}), r"'action': expected shape \(\.\.\., 8, 3\), got \(8, 2\)"),
        (TensorDict({"action": torch.full((8, 3), float("nan"))}), r"'action': plan must be finite, got nan at index \(0, 0\)"),
        (TensorDict({"action": torch.zeros(8, 3), "planner": {"proposals": torch.zeros(4, 8, 2)}}), r"\('planner', 'proposals'\): expected shape \(\.\.\., K, 8, 3\)"),
        (TensorDict({"plan": torch.zeros(8, 3)}), "missing key 'action'"),
    ],
)
def test_bad_policy_output_names_the_key_and_the_value(td, message):
    with pytest.raises(ValueError, match=message):
        validate_policy_output(td)
