"""Codec, priors and the MeanFlow objective, on analytic cases."""

import math

import pytest
import torch

from meanfuser_policy.model.codec import TrajectoryCodec
from meanfuser_policy.model.meanflow import MeanFlow, MeanFlowConfig
from meanfuser_policy.model.priors import GaussianMixturePrior, StandardGaussianPrior, kmeans, manual_mode_plans


def plans_at(speeds, lateral=0.0) -> torch.Tensor:
    s = torch.linspace(0.5, 4.0, 8)
    out = []
    for v in speeds:
        y = lateral * s / 4.0
        out.append(torch.stack([v * s, y, torch.full((8,), math.atan2(lateral / 4.0, v))], -1))
    return torch.stack(out)


def fitted_codec(plans):
    codec = TrajectoryCodec()
    codec.fit(plans)
    return codec


def test_codec_round_trip_and_normalised_range():
    plans = torch.cat([plans_at(torch.rand(50) * 30), plans_at(torch.rand(50) * 30, lateral=3.5)])
    codec = fitted_codec(plans)
    z = codec.encode(plans)
    assert z.shape == (100, 8, 4)
    assert z[..., :2].abs().max() <= 1.0 + 1e-5  # range = max(max - mean, mean - min)
    assert torch.allclose(codec.decode(z), plans, atol=1e-4)


def test_codec_rejects_plans_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"expected shape \(\.\.\., 8, 3\), got \(4, 24\)"):
        TrajectoryCodec().fit(torch.zeros(4, 24))


def test_kmeans_finds_separated_clusters():
    g = torch.Generator().manual_seed(0)
    points = torch.cat([torch.randn(30, 2, generator=g) * 0.1 + c for c in (torch.tensor([0.0, 0.0]), torch.tensor([5.0, 5.0]), torch.tensor([-5.0, 5.0]))])
    centres, labels = kmeans(points, 3)
    assert sorted(torch.bincount(labels).tolist()) == [30, 30, 30]
    assert torch.cdist(centres, torch.tensor([[0.0, 0.0], [5.0, 5.0], [-5.0, 5.0]])).min(0).values.max() < 0.1


def test_gmn_means_are_cluster_averages_and_samples_match_the_buffers():
    slow, fast = plans_at(torch.full((40,), 5.0)), plans_at(torch.full((40,), 25.0))
    plans = torch.cat([slow, fast])
    codec = fitted_codec(plans)
    prior = GaussianMixturePrior(2, std=0.1, mean_scale=0.5)
    prior.fit(plans, codec)
    expected = sorted([codec.encode(slow).mean((0, 1))[0].item(), codec.encode(fast).mean((0, 1))[0].item()])
    assert sorted(prior.means[:, 0].tolist()) == pytest.approx(expected, abs=1e-5)
    # Training noise comes from the nearest component.
    slow_component = prior.component_of(slow[:1]).item()
    assert (prior.component_of(slow) == slow_component).all() and (prior.component_of(fast) != slow_component).all()
    g = torch.Generator().manual_seed(0)
    e = prior.sample_proposals(4000, generator=g)  # (B, K, 8, 4), component k in slot k
    assert e.shape == (4000, 2, 8, 4)
    assert e.mean((0, 2)) == pytest.approx(0.5 * prior.means, abs=0.01)
    assert e.std((0, 2)).mean().item() == pytest.approx(0.1, abs=0.005)


def test_manual_gmn_modes_spread_over_speeds_and_lanes():
    plans = plans_at(torch.linspace(5, 30, 100))
    modes = manual_mode_plans(plans, 8)
    assert modes.shape == (8, 8, 3)
    assert set(torch.sign(modes[:, -1, 1]).tolist()) == {-1.0, 0.0, 1.0}
    assert modes[:, -1, 0].max() > 2 * modes[:, -1, 0].min()
    prior = GaussianMixturePrior(8, method="manual")
    prior.fit(plans, fitted_codec(plans))
    assert bool(prior.fitted) and torch.isfinite(prior.means).all()


def test_standard_gaussian_prior_shapes():
    prior = StandardGaussianPrior(5)
    assert prior.sample_proposals(3).shape == (3, 5, 8, 4)
    assert prior.sample_for_targets(torch.zeros(2, 8, 3)).shape == (2, 8, 4)


def test_time_sampler_orders_r_t_and_ties_half_of_them():
    r, t = MeanFlow(MeanFlowConfig(prob_r_eq_t=0.5)).sample_times(20000, generator=torch.Generator().manual_seed(0))
    assert (r <= t).all() and (r > 0).all() and (t < 1).all()
    assert (r == t).float().mean().item() == pytest.approx(0.5, abs=0.02)


class AffineVelocity(torch.nn.Module):
    """u(z, r, t) = a * z + b * t + c * r: smooth, with a closed-form du/dt along (v, 0, 1)."""

    def __init__(self) -> None:
        super().__init__()
        self.a, self.b, self.c = (torch.nn.Parameter(torch.tensor(x)) for x in (0.3, -0.7, 0.2))

    def forward(self, z, r, t):
        return self.a * z + self.b * t.reshape(-1, 1, 1) + self.c * r.reshape(-1, 1, 1)


def test_meanflow_loss_uses_the_jvp_and_both_jvp_modes_agree():
    g = torch.Generator().manual_seed(0)
    x, e = torch.randn(16, 8, 4, generator=g), torch.randn(16, 8, 4, generator=g)
    r, t = MeanFlow().sample_times(16, generator=g)
    model = AffineVelocity()
    losses = {}
    for mode in ("func", "autograd"):
        model.zero_grad()
        loss, _ = MeanFlow(MeanFlowConfig(jvp_mode=mode)).loss(model, x, e, r, t)
        loss.backward()
        losses[mode] = (loss.item(), [p.grad.clone() for p in model.parameters()])
    # Closed form: du/dt = a * v + b; target u + (t - r) du/dt vs v.
    tt, rr = t.reshape(-1, 1, 1), r.reshape(-1, 1, 1)
    z, v = (1 - tt) * x + tt * e, e - x
    u = model(z, r, t)
    expected = (u + (tt - rr) * (model.a * v + model.b) - v).abs().mean().item()
    assert losses["func"][0] == pytest.approx(expected, rel=1e-5)
    assert losses["autograd"][0] == pytest.approx(expected, rel=1e-5)
    for a, b in zip(losses["func"][1], losses["autograd"][1]):
        assert torch.allclose(a, b, atol=1e-5)  # stopgrad(du/dt): identical gradients


def test_with_r_equal_t_the_loss_is_flow_matching():
    g = torch.Generator().manual_seed(1)
    x, e = torch.randn(8, 8, 4, generator=g), torch.randn(8, 8, 4, generator=g)
    t = torch.rand(8, generator=g)
    model = AffineVelocity()
    loss, _ = MeanFlow().loss(model, x, e, t, t)
    z = (1 - t.reshape(-1, 1, 1)) * x + t.reshape(-1, 1, 1) * e
    assert loss.item() == pytest.approx((model(z, t, t) - (e - x)).abs().mean().item(), rel=1e-6)


@pytest.mark.parametrize("steps", [1, 2, 5, 10])
def test_samplers_are_exact_for_a_straight_flow(steps):
    # Data x and noise e joined by a straight line: u(z, r, t) = e - x for every (r, t).
    g = torch.Generator().manual_seed(2)
    x, e = torch.randn(4, 8, 4, generator=g), torch.randn(4, 8, 4, generator=g)
    u = lambda z, r, t: e - x  # noqa: E731
    assert torch.allclose(MeanFlow.sample(u, e, steps), x, atol=1e-5)
    assert torch.allclose(MeanFlow.sample(u, e, steps, mean_velocity=False), x, atol=1e-5)


def test_mean_velocity_sampler_passes_the_interval_to_the_model():
    seen = []

    def u(z, r, t):
        seen.append((round(r[0].item(), 3), round(t[0].item(), 3)))
        return torch.zeros_like(z)

    MeanFlow.sample(u, torch.zeros(1, 8, 4), steps=2)
    assert seen == [(0.5, 1.0), (0.0, 0.5)]


def test_meanflow_config_names_the_bad_field():
    with pytest.raises(ValueError, match="prob_r_eq_t.*1.5"):
        MeanFlowConfig(prob_r_eq_t=1.5)
    with pytest.raises(ValueError, match="jvp_mode.*'fast'"):
        MeanFlowConfig(jvp_mode="fast")
