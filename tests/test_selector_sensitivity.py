"""The selector-sensitivity check measures what it says: the averaging selector moves with its proposals."""

import pytest
import torch

from meanfuser_policy.eval.selector_sensitivity import pose_distance, selector_sensitivity
from test_baselines import transfuser
from test_meanfuser_policy import batch, make_policy


def test_the_average_selector_moves_exactly_as_its_proposals_mean():
    policy = make_policy(selector="average").eval()
    b = batch()
    row = selector_sensitivity(policy, b, b["action"], steps=3, seed=5)
    model = policy.model
    with torch.no_grad():
        enc = model.encode_scene(*policy._inputs(b))
        latent = model.sample_proposals(enc["scene_tokens"], generator=torch.Generator().manual_seed(5))
        more = model.sample_proposals(enc["scene_tokens"], 3, torch.Generator().manual_seed(5))
        mean_plan = model.codec.decode(latent.mean(1))
        other = pose_distance(model.codec.decode(latent.roll(1, 0).mean(1)), mean_plan).mean()
        first = pose_distance(model.codec.decode(latent[:, 0]), mean_plan).mean()
        steps3 = pose_distance(model.codec.decode(more.mean(1)), mean_plan).mean()
    assert row["other_scene_plan_move"] == pytest.approx(float(other), rel=1e-5)
    assert row["all_first_plan_move"] == pytest.approx(float(first), rel=1e-5)
    assert row["steps3_plan_move"] == pytest.approx(float(steps3), rel=1e-5) and row["steps3_proposal_move"] > 0
    assert row["plan_error"] == pytest.approx(float(pose_distance(mean_plan, b["action"].reshape(-1, 8, 3)).mean()), rel=1e-5)


def test_a_single_frame_and_a_single_plan_policy_are_refused():
    one = {k: v[:1] for k, v in batch().items()}
    with pytest.raises(ValueError, match="at least 2"):
        selector_sensitivity(make_policy().eval(), one)
    with pytest.raises(TypeError, match="MeanFuser-family"):
        selector_sensitivity(transfuser().eval(), batch())
