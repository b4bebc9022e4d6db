"""Contract of the MeanFuser network and its LeRobot policy: shapes, losses, gradients, save/load, errors."""

import pytest
import torch

from meanfuser_policy.policy.configuration_bev_planner import default_input_features, default_output_features
from meanfuser_policy.policy.configuration_meanfuser import MeanFuserConfig
from meanfuser_policy.policy.modeling_meanfuser import MeanFuserPolicy

B = 4


def straight_plans(n: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    s = torch.linspace(0.5, 4.0, 8)
    speeds = 5 + 25 * torch.rand(n, generator=g)
    lateral = torch.randint(-1, 2, (n,), generator=g).float() * 3.5
    return torch.stack([speeds[:, None] * s, lateral[:, None] * s / 4, torch.zeros(n, 8)], -1)


def small_config(**overrides) -> MeanFuserConfig:
    fields = dict(d_model=32, num_heads=4, encoder_ffn_dim=64, head_ffn_dim=64, arm_ffn_dim=64, num_context_tokens=6,
                  encoder_layers=1, arm_layers=1, num_proposals=4)
    fields.update(overrides)
    return MeanFuserConfig(input_features=default_input_features(), output_features=default_output_features(), device="cpu", **fields)


def make_policy(**overrides) -> MeanFuserPolicy:
    torch.manual_seed(0)
    policy = MeanFuserPolicy(small_config(**overrides))
    policy.model.fit_on_plans(straight_plans(64))
    return policy


def batch(seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    return {
        "observation.images.bev": torch.randn(B, 3, 128, 64, generator=g),
        "observation.state": torch.randn(B, 7, generator=g),
        "action": straight_plans(B, seed).reshape(B, 24),
        "observation.bev_semantic": torch.randint(0, 5, (B, 128, 64), generator=g),
    }


@pytest.mark.parametrize("selector", ["arm", "classifier", "average", "residual_arm"])
@pytest.mark.parametrize("prior", ["gmn", "gaussian"])
def test_outputs_have_the_documented_shapes(prior, selector):
    policy = make_policy(prior=prior, selector=selector).eval()
    out = policy.plan(batch())
    assert out["action"].shape == (B, 8, 3) and out["proposals"].shape == (B, 4, 8, 3) and out["weights"].shape == (B, 4)
    assert policy.select_action(batch()).shape == (B, 24)
    assert torch.isfinite(out["proposals"]).all()
    if selector == "average":
        assert torch.allclose(out["action"][..., :2], out["proposals"][..., :2].mean(1), atol=1e-4)
    if selector == "classifier":  # the classifier returns one of the proposals
        assert (out["action"][:, None] - out["proposals"]).abs().amax((2, 3)).min(1).values.max() < 1e-4


@pytest.mark.parametrize("selector", ["arm", "classifier", "residual_arm"])
def test_gradients_reach_every_parameter(selector):
    policy = make_policy(selector=selector)
    if selector == "residual_arm":  # its offset's last layer starts at zero, which blocks the layers before it
        opt = torch.optim.SGD(policy.parameters(), lr=1e-2)
        policy.forward(batch())[0].backward()
        opt.step()
        opt.zero_grad()
    loss, parts = policy.forward(batch())
    assert torch.isfinite(loss) and set(parts) == {"loss_meanflow", "loss_selector", "loss_map"}
    loss.backward()
    missing = [n for n, p in policy.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0]
    assert missing == []


def test_residual_arm_starts_from_its_weighted_proposals_and_learns_to_weight_the_nearest():
    from meanfuser_policy.model.selectors import ResidualReconstruction

    torch.manual_seed(0)
    arm = ResidualReconstruction(num_proposals=4, d_model=32, num_heads=4, ffn_dim=64, num_layers=1, hidden_dim=64)
    proposals, context = torch.randn(B, 4, 8, 4), torch.randn(B, 6, 32)
    plan, weights = arm(proposals, context)
    assert torch.allclose(plan, torch.einsum("bk,bksc->bsc", weights, proposals), atol=1e-6)
    # A target next to proposal 2: the cross-entropy term pulls the weights there.
    target = proposals[:, 2] + 0.01 * torch.randn(B, 8, 4)
    opt = torch.optim.Adam(arm.parameters(), lr=3e-3)
    before = weights[:, 2].mean().item()
    for _ in range(60):
        plan, weights = arm(proposals, context)
        loss = arm.loss(plan, weights, proposals, target)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert weights[:, 2].mean().item() > max(0.8, before + 0.3)
    assert (plan - target).abs().mean() < 0.5 * (proposals.mean(1) - target).abs().mean()


def test_loss_falls_on_a_fixed_batch():
    policy = make_policy()
    opt = torch.optim.Adam(policy.parameters(), lr=1e-3)
    torch.manual_seed(0)
    fixed = batch()
    losses = []
    for _ in range(40):
        loss, _ = policy.forward(fixed)
        losses.append(loss.item())
        opt.zero_grad()
        loss.backward()
        opt.step()
    # The loss is stochastic (noise, times): compare the first and last five steps.
    assert sum(losses[-5:]) < 0.7 * sum(losses[:5])


def test_both_jvp_modes_give_the_same_loss_on_the_real_head():
    policy = make_policy()
    losses = []
    for mode in ("func", "autograd"):
        policy.model.meanflow.config.jvp_mode = mode
        torch.manual_seed(3)
        losses.append(policy.forward(batch())[1]["loss_meanflow"])
    assert losses[0] == pytest.approx(losses[1], rel=1e-5)


def test_head_jvp_matches_finite_differences():
    policy = make_policy().double()
    head = policy.model.head
    g = torch.Generator().manual_seed(0)
    scene = torch.randn(2, policy.model.encoder.num_bev_tokens + 6, 32, generator=g, dtype=torch.float64)
    z, v = torch.randn(2, 1, 8, 4, generator=g, dtype=torch.float64), torch.randn(2, 1, 8, 4, generator=g, dtype=torch.float64)
    r, t = torch.tensor([0.2, 0.1], dtype=torch.float64), torch.tensor([0.7, 0.4], dtype=torch.float64)
    u = lambda z, r, t: head(z, r, t, scene)  # noqa: E731
    _, jvp = torch.func.jvp(u, (z, r, t), (v, torch.zeros_like(r), torch.ones_like(t)))
    h = 1e-6
    fd = (u(z + h * v, r, t + h) - u(z - h * v, r, t - h)) / (2 * h)
    assert torch.allclose(jvp, fd, atol=1e-6)


@pytest.mark.parametrize("selector", ["arm", "residual_arm"])
def test_save_and_load_round_trip_exactly(tmp_path, selector):
    policy = make_policy(selector=selector).eval()
    policy.save_pretrained(tmp_path)
    loaded = MeanFuserPolicy.from_pretrained(tmp_path).eval()
    for name, buf in policy.model.prior.named_buffers():
        assert torch.equal(buf, dict(loaded.model.prior.named_buffers())[name]), name
    torch.manual_seed(5)
    a = policy.plan(batch())
    torch.manual_seed(5)
    b = loaded.plan(batch())
    assert torch.equal(a["action"], b["action"]) and torch.equal(a["proposals"], b["proposals"])


def test_an_unfitted_policy_says_so():
    policy = MeanFuserPolicy(small_config()).eval()
    with pytest.raises(RuntimeError, match="not fitted"):
        policy.plan(batch())


def test_bad_config_and_batches_name_the_field():
    with pytest.raises(ValueError, match="selector.*'vote'"):
        small_config(selector="vote")
    with pytest.raises(ValueError, match="num_heads.*d_model = 30"):
        small_config(d_model=30, num_heads=4)
    with pytest.raises(ValueError, match="format_version.*version 0"):
        small_config(format_version=0)
    cfg = small_config()
    cfg.output_features = {}
    with pytest.raises(ValueError, match=r"output_features\['action'\]"):
        MeanFuserPolicy(cfg)
    policy = make_policy()
    bad = batch()
    del bad["observation.state"]
    with pytest.raises(KeyError, match="observation.state"):
        policy.forward(bad)
    bad = batch()
    bad["action"] = bad["action"].reshape(B, 8, 3)[:, :6].reshape(B, 18)
    with pytest.raises(Exception, match="18|action"):
        policy.forward(bad)
