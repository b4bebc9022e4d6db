"""The plan-consistency check reads picks and plan speeds from a real closed-loop episode."""

import torch

from meanfuser_policy import registry
from meanfuser_policy.eval.plan_consistency import episode_consistency, plan_speed


def test_plan_speed_of_a_straight_plan():
    plan = torch.zeros(8, 3)
    plan[:, 0] = 10.0 * 0.5 * torch.arange(1, 9)  # 10 m/s, poses 0.5 s apart
    assert abs(plan_speed(plan) - 10.0) < 1e-5


def test_a_single_plan_policy_has_no_picks_and_a_steady_speed():
    row = episode_consistency(registry.make_policy("constant_velocity"), "highway", seed=1_000_000, max_steps=4)
    assert row["steps"] == 4 and row["pick_changes"] is None
    assert row["mean_speed_change"] < 0.5  # constant velocity plans the current speed, which barely changes
