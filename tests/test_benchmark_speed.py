"""The speed benchmark builds every method's network from its cell and times what it claims to."""

import pytest
import torch

from meanfuser_policy.benchmark import speed
from meanfuser_policy.benchmark.cells import cell


@pytest.mark.parametrize("name", [c.name for c in speed.method_cells()])
def test_every_method_plans_from_random_inputs(name):
    timed = speed.build(cell(name), "cpu")
    with torch.no_grad():
        enc = timed.encode(timed.inputs(2))
        plans = timed.head(enc)
    assert plans.shape == (2, 8, 3) and torch.isfinite(plans).all()
    assert timed.parameters > 0


@pytest.mark.parametrize(("name", "evaluations"), [("meanfuser", 1), ("flow_matching_n10", 10)])
def test_head_timing_runs_the_cells_number_of_head_evaluations(name, evaluations):
    # flow_matching_n10 reuses flow_matching_n1's network; its head must sample with 10 evaluations
    timed = speed.build(cell(name), "cpu")
    calls = []
    timed.module.model.head.register_forward_hook(lambda *_: calls.append(1))
    with torch.no_grad():
        enc = timed.encode(timed.inputs(1))
        timed.head(enc)
    assert len(calls) == evaluations


def test_ratios_are_relative_to_meanfuser():
    rows = [{"method": "meanfuser", "head_b1_ms": 2.0, "end_to_end_b1_ms": 4.0, "throughput_b64": 100.0},
            {"method": "slow", "head_b1_ms": 10.0, "end_to_end_b1_ms": 6.0, "throughput_b64": 25.0}]
    slow = speed.with_ratios(rows)[1]
    assert (slow["head_b1_ratio"], slow["end_to_end_b1_ratio"], slow["throughput_b64_ratio"]) == (5.0, 1.5, 4.0)
