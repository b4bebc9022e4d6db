"""Contract of the baselines behind MeanFuser's interfaces: shapes, losses, gradients, save/load, the
TensorDict face and the registry."""

import math
import os

import pytest
import torch

from meanfuser_policy import registry
from meanfuser_policy.envs.bev import BevSpec
from meanfuser_policy.model.diffusiondrive import sample_bev
from meanfuser_policy.policy.configuration_diffusiondrive import DiffusionDriveConfig
from meanfuser_policy.policy.configuration_bev_planner import default_input_features, default_output_features
from meanfuser_policy.policy.configuration_transfuser import TransFuserConfig
from meanfuser_policy.policy.modeling_diffusiondrive import DiffusionDrivePolicy
from meanfuser_policy.policy.modeling_transfuser import TransFuserPolicy

from test_meanfuser_policy import B, batch, straight_plans
from test_meanfuser_tensordict import observation, save_run

SMALL = dict(d_model=32, num_heads=4, encoder_ffn_dim=64, num_context_tokens=6, encoder_layers=1)


def transfuser(**overrides) -> TransFuserPolicy:
    torch.manual_seed(0)
    fields = {**SMALL, "head_ffn_dim": 64, **overrides}
    config = TransFuserConfig(input_features=default_input_features(), output_features=default_output_features(), device="cpu", **fields)
    policy = TransFuserPolicy(config)
    policy.model.fit_on_plans(straight_plans(64))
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


def diffusiondrive(**overrides) -> DiffusionDrivePolicy:
    torch.manual_seed(0)
    fields = {**SMALL, "decoder_ffn_dim": 64, "num_anchors": 6, "point_embed_dim": 8, **overrides}
    config = DiffusionDriveConfig(input_features=default_input_features(), output_features=default_output_features(), device="cpu", **fields)
    policy = DiffusionDrivePolicy(config)
    policy.model.fit_on_plans(straight_plans(64))
    return policy


def test_bev_sampling_reads_the_pixel_under_an_ego_point():
    spec = BevSpec()
    feature = torch.zeros(1, 1, spec.height_px, spec.width_px)
    row, col = 40, 20
    feature[0, 0, row, col] = 1.0
    x = (spec.height_px - (row + 0.5)) / spec.pixels_per_meter - spec.back_m
    y = (spec.width_px / 2 - (col + 0.5)) / spec.pixels_per_meter
    points = torch.tensor([[[[x, y], [x + 5.0, y]]]])  # (1, 1, 2, 2): on the pixel, then 5 m ahead of it
    out = sample_bev(feature, points, (spec.height_px, spec.width_px), spec.pixels_per_meter, spec.back_m)
    assert out.shape == (1, 1, 2, 1)
    assert out[0, 0, 0, 0] == pytest.approx(1.0, abs=1e-5) and out[0, 0, 1, 0] == pytest.approx(0.0, abs=1e-5)


def test_diffusiondrive_outputs_the_best_scored_of_its_anchored_modes():
    policy = diffusiondrive().eval()
    assert policy.model.inference_timesteps() == [10, 0]  # the public code's two passes
    out = policy.plan(batch())
    assert out["action"].shape == (B, 8, 3) and out["proposals"].shape == (B, 6, 8, 3) and out["weights"].shape == (B, 6)
    best = out["weights"].argmax(1)
    assert torch.equal(out["action"], out["proposals"][torch.arange(B), best])
    assert ((out["weights"] > 0) & (out["weights"] < 1)).all()
    # the anchors are k-means centres of the training plans, inside the normalisation range
    z = policy.model.normalize(policy.model.anchors)
    assert z.abs().max() < 1 and policy.model.anchors[:, -1, 0].max() > 60


def test_diffusiondrive_gradients_reach_every_parameter_and_the_loss_falls():
    policy = diffusiondrive()
    loss, parts = policy.forward(batch())
    assert set(parts) == {"loss_score", "loss_trajectory", "loss_map"}
    loss.backward()
    assert [n for n, p in policy.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0] == []
    opt = torch.optim.Adam(policy.parameters(), lr=3e-3)
    fixed = batch()
    losses = []
    for _ in range(40):  # noise levels and noise are drawn anew each step: compare five-step sums
        loss, parts = policy.forward(fixed)
        losses.append(loss.item() - parts["loss_map"])  # the random map label cannot be learnt
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert sum(losses[-5:]) < 0.85 * sum(losses[:5])


def test_diffusiondrive_save_load_round_trip_and_unfitted_error(tmp_path):
    policy = diffusiondrive().eval()
    policy.save_pretrained(tmp_path)
    loaded = DiffusionDrivePolicy.from_pretrained(tmp_path).eval()
    assert torch.equal(loaded.model.anchors, policy.model.anchors) and bool(loaded.model.fitted)
    runs = [p.model.plan(*p._inputs(batch()), generator=torch.Generator().manual_seed(1)) for p in (policy, loaded)]
    assert torch.equal(runs[0]["proposals"], runs[1]["proposals"])
    config = DiffusionDriveConfig(input_features=default_input_features(), output_features=default_output_features(), device="cpu", **SMALL)
    with pytest.raises(RuntimeError, match="anchors are not fitted"):
        DiffusionDrivePolicy(config).plan(batch())
    with pytest.raises(ValueError, match="inference_noise_level: expected a noise level in"):
        DiffusionDriveConfig(inference_noise_level=2000)


def _save_tiny_lerobot_diffusion(root):
    """A small untrained LeRobot diffusion checkpoint with its processors, saved as lerobot-train saves one."""
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy
    from lerobot.policies.factory import make_pre_post_processors

    torch.manual_seed(0)
    config = DiffusionConfig(
        input_features=default_input_features(), output_features=default_output_features(), device="cpu",
        n_obs_steps=2, horizon=8, n_action_steps=1, drop_n_last_frames=6, down_dims=(16, 32), num_inference_steps=2,
        pretrained_backbone_weights=None, spatial_softmax_num_keypoints=8, diffusion_step_embed_dim=16,  # no downloads here
    )
    policy = DiffusionPolicy(config)
    plans = straight_plans(64).reshape(64, 24)
    stats = {
        "observation.images.bev": {"mean": torch.full((3, 1, 1), 0.5), "std": torch.full((3, 1, 1), 0.25)},
        "observation.state": {"min": torch.zeros(7), "max": torch.full((7,), 30.0)},
        "action": {"min": plans.min(0).values, "max": plans.max(0).values},
    }
    pre, post = make_pre_post_processors(config, dataset_stats=stats)
    path = root / "checkpoints" / "last" / "pretrained_model"
    for part in (policy, pre, post):
        part.save_pretrained(path)
    return stats


def test_a_lerobot_diffusion_policy_drives_through_the_registry(tmp_path):
    """LeRobot's own diffusion policy (the external peer) gets its TensorDict face from the registry."""
    from meanfuser_policy.policy.lerobot_actor import LeRobotActor

    stats = _save_tiny_lerobot_diffusion(tmp_path)
    actor = registry.make_policy(str(tmp_path))
    assert isinstance(actor, LeRobotActor) and actor.in_keys[-1] == "is_init" and actor.out_keys == ["action"]
    td = observation((2,))
    td["is_init"] = torch.ones(2, 1, dtype=torch.bool)
    out = actor(td)
    assert out["action"].shape == (2, 8, 3) and torch.isfinite(out["action"]).all()
    # unnormalised into the training plans' range (min-max normalisation, clipped noise)
    low, high = stats["action"]["min"].reshape(8, 3), stats["action"]["max"].reshape(8, 3)
    assert ((out["action"] >= low - 1e-3) & (out["action"] <= high + 1e-3)).all()


def test_a_fresh_process_loads_a_lerobot_diffusion_checkpoint_by_path(tmp_path):
    """The evaluation command runs in a process that never imported LeRobot's diffusion config: the
    registry must register LeRobot's policy types itself (it once knew only this package's)."""
    import subprocess
    import sys

    _save_tiny_lerobot_diffusion(tmp_path)
    code = "import sys; from meanfuser_policy import registry; print(type(registry.make_policy(sys.argv[1])).__name__)"
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True,
                          env={**os.environ, "HF_HUB_OFFLINE": "1"})
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines()[-1] == "LeRobotActor"
