"""The plan-consistency check reads picks and plan speeds from a real closed-loop episode."""

import numpy as np
import torch

from meanfuser_policy import registry
from meanfuser_policy.envs.tracker import planned_speed
from meanfuser_policy.eval.plan_consistency import episode_consistency


def test_planned_speed_of_a_straight_plan_is_the_same_for_torch_and_numpy():
    plan = torch.zeros(2, 8, 3)
    plan[0, :, 0] = 10.0 * 0.5 * torch.arange(1, 9)  # 10 m/s, poses 0.5 s apart
    plan[1, :, 0] = 4.0 * 0.5 * torch.arange(1, 9)
    plan[1, :, 1] = 3.0  # a lateral offset does not count as forward speed
    assert torch.allclose(planned_speed(plan), torch.tensor([10.0, 4.0]))
    assert np.allclose(planned_speed(plan.numpy()), [10.0, 4.0])


def test_a_single_plan_policy_has_no_picks_and_a_steady_speed():
    row = episode_consistency(registry.make_policy("constant_velocity"), "highway", seed=1_000_000, max_steps=4)
    assert row["steps"] == 4 and row["pick_changes"] is None
    assert row["mean_speed_change"] < 0.5  # constant velocity plans the current speed, which barely changes


def test_a_stochastic_policy_gives_the_same_row_on_every_run():
    from tensordict.nn import TensorDictModule
    from test_eval_run import NoisySpeed

    policy = TensorDictModule(NoisySpeed(), in_keys=["observation.state"], out_keys=["action"])
    rows = []
    for _ in range(2):
        torch.rand(7)  # the caller's RNG state differs between the runs
        rows.append(episode_consistency(policy, "highway", seed=1_000_000, max_steps=4))
    assert rows[0]["mean_speed_change"] > 0.1  # the noise does move the plan speed
    assert rows[0] == rows[1]
