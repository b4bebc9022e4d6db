"""Contract of the baselines behind MeanFuser's interfaces: shapes, losses, gradients, save/load, the
TensorDict face and the registry."""

import math

import pytest
import torch

from meanfuser_policy import registry
from meanfuser_policy.policy.configuration_bev_planner import default_input_features, default_output_features
from meanfuser_policy.policy.configuration_transfuser import TransFuserConfig
from meanfuser_policy.policy.modeling_transfuser import TransFuserPolicy

from test_meanfuser_policy import B, batch, straight_plans
from test_meanfuser_tensordict import observation, save_run

SMALL = dict(d_model=32, num_heads=4, encoder_ffn_dim=64, num_context_tokens=6, encoder_layers=1)


def transfuser(**overrides) -> TransFuserPolicy:
    torch.manual_seed(0)
    fields = {**SMALL, "head_ffn_dim": 64, **overrides}
    config = TransFuserConfig(input_features=default_input_features(), output_features=default_output_features(), device="cpu", **fields)
    policy = TransFuserPolicy(config)
    policy.model.fit_plan_statistics(straight_plans(64))
    return policy


def test_transfuser_regresses_one_plan_with_a_bounded_heading():
    policy = transfuser().eval()
    out = policy.plan(batch())
    assert set(out) == {"action"} and out["action"].shape == (B, 8, 3)
    assert out["action"][..., 2].abs().max() <= math.pi
    assert policy.select_action(batch()).shape == (B, 24)


def test_transfuser_gradients_reach_every_parameter_and_the_loss_falls():
    policy = transfuser()
    loss, parts = policy.forward(batch())
    assert set(parts) == {"loss_trajectory", "loss_map"}
    loss.backward()
    assert [n for n, p in policy.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0] == []
    opt = torch.optim.Adam(policy.parameters(), lr=1e-3)
    fixed = batch()
    losses = []
    for _ in range(60):
        loss, parts = policy.forward(fixed)
        losses.append(parts["loss_trajectory"])
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert losses[-1] < 0.5 * losses[0]  # metres of L1 on a fixed batch (the random map label cannot be learnt)


def test_transfuser_save_load_and_tensordict_face(tmp_path):
    policy = transfuser().eval()
    policy.save_pretrained(tmp_path / "direct")
    loaded = TransFuserPolicy.from_pretrained(tmp_path / "direct").eval()
    assert torch.equal(loaded.model.xy_std, policy.model.xy_std) and not torch.equal(loaded.model.xy_std, torch.ones(8, 2))
    assert torch.equal(policy.plan(batch())["action"], loaded.plan(batch())["action"])
    actor = registry.make_policy(str(save_run(policy, tmp_path / "run")))
    assert actor.out_keys == ["action"]  # no proposals: the evaluation skips the proposal metrics
    out = actor(observation((2,)))
    assert out["action"].shape == (2, 8, 3) and ("planner", "proposals") not in out.keys(True)


def test_transfuser_config_names_the_bad_field():
    with pytest.raises(ValueError, match="trajectory_loss_weight: expected > 0, got 0"):
        TransFuserConfig(trajectory_loss_weight=0)
    with pytest.raises(ValueError, match="backbone: expected one of"):
        TransFuserConfig(backbone="vit")
