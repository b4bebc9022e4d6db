import pytest
import torch
from tensordict import TensorDict

from meanfuser_policy import registry


def test_builtins_are_listed_and_made():
    assert {"constant_velocity", "reference", "demonstrator"} <= set(registry.list_policies())
    policy = registry.make_policy("constant_velocity")
    out = policy(TensorDict({"observation.state": torch.tensor([10.0, 0, 0, 0, 1, 0, 0])}))
    assert out["action"].shape == (8, 3) and out["action"][-1, 0] == pytest.approx(40.0)


def test_unknown_and_duplicate_names_are_refused():
    with pytest.raises(KeyError, match="unknown policy 'nope'.*constant_velocity"):
        registry.make_policy("nope")
    with pytest.raises(ValueError, match="already registered"):
        registry.register_policy("reference", lambda: None)
