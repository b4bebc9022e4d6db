"""The selector-sensitivity check measures what it says: the averaging selector moves with its proposals."""

import json

import pytest
import torch

from meanfuser_policy.eval.selector_sensitivity import pose_distance, read_rows, selector_sensitivity, write_rows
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


def test_rows_replace_an_earlier_row_of_the_same_checkpoint(tmp_path):
    out = tmp_path / "s.jsonl"
    write_rows([{"checkpoint": "a", "x": 1}, {"checkpoint": "b", "x": 1}], out)
    write_rows([{"checkpoint": "a", "x": 2}], out)
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert rows == [{"checkpoint": "a", "x": 2}, {"checkpoint": "b", "x": 1}]


def test_rows_keyed_by_several_fields_replace_only_the_row_with_all_of_them_equal(tmp_path):
    out, key = tmp_path / "p.jsonl", ("policy", "seed")
    write_rows([{"policy": "a", "seed": 1, "x": 1}, {"policy": "a", "seed": 2, "x": 1}], out, key=key)
    write_rows([{"policy": "a", "seed": 2, "x": 2}, {"policy": "b", "seed": 1, "x": 2}], out, key=key)
    assert read_rows(out, key) == {("a", 1): {"policy": "a", "seed": 1, "x": 1}, ("a", 2): {"policy": "a", "seed": 2, "x": 2},
                                   ("b", 1): {"policy": "b", "seed": 1, "x": 2}}
