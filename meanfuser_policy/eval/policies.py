"""Reference policies as TensorDict modules, and the check every evaluated policy's output must pass.

An evaluated policy is any TensorDict module that writes ``action`` ``(..., 8, 3)`` (an ego-frame plan)
and optionally ``("planner", "proposals")`` ``(..., K, 8, 3)``. The reference planner and the
demonstrator are privileged: their plans are computed in the env (:mod:`meanfuser_policy.eval.privileged`)
and these modules copy them to ``action``; constant velocity needs only ``observation.state``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule

from meanfuser_policy.envs.plan_tracking_env import OBS_STATE
from meanfuser_policy.envs.tracker import PLAN_DT, PLAN_HORIZON_STEPS
from meanfuser_policy.eval.privileged import DEMONSTRATOR_PLAN, REFERENCE_PLAN

ACTION = "action"
PROPOSALS = ("planner", "proposals")


class ConstantVelocityPlan(torch.nn.Module):
    """Straight ahead at the current speed: the simplest planner and a lower bound."""

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        times = torch.arange(1, PLAN_HORIZON_STEPS + 1, dtype=state.dtype, device=state.device) * PLAN_DT
        x = state[..., 0:1] * times
        return torch.stack([x, torch.zeros_like(x), torch.zeros_like(x)], dim=-1)


class CopyPlan(torch.nn.Module):
    def forward(self, plan: torch.Tensor) -> torch.Tensor:
        return plan.clone()


def constant_velocity_policy() -> TensorDictModule:
    return TensorDictModule(ConstantVelocityPlan(), in_keys=[OBS_STATE], out_keys=[ACTION])


def reference_policy() -> TensorDictModule:
    return TensorDictModule(CopyPlan(), in_keys=[REFERENCE_PLAN], out_keys=[ACTION])


def demonstrator_policy() -> TensorDictModule:
    return TensorDictModule(CopyPlan(), in_keys=[DEMONSTRATOR_PLAN], out_keys=[ACTION])


@contextmanager
def seeded_noise(seed: int) -> Iterator[None]:
    """Seed torch's global RNG, where a stochastic policy (a prior's noise) draws from, for the block.

    Evaluation seeds it from an episode so that a rerun drives the same episodes; ``fork_rng`` gives the
    caller its own RNG state back afterwards."""
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        yield


def validate_policy_output(td: TensorDictBase) -> None:
    """Raise ``ValueError`` naming the key and the bad shape or value of a policy's output."""
    if ACTION not in td.keys():
        raise ValueError(f"policy output: missing key {ACTION!r}; expected an ego-frame plan (..., {PLAN_HORIZON_STEPS}, 3)")
    checks = [(ACTION, (PLAN_HORIZON_STEPS, 3))]
    if PROPOSALS in td.keys(True):
        checks.append((PROPOSALS, (None, PLAN_HORIZON_STEPS, 3)))
    for key, tail in checks:
        value = td.get(key)
        shape = tuple(value.shape[-len(tail):])
        if len(value.shape) < len(tail) or any(t is not None and s != t for s, t in zip(shape, tail)):
            want = "(..., " + ", ".join("K" if t is None else str(t) for t in tail) + ")"
            raise ValueError(f"policy output {key!r}: expected shape {want}, got {tuple(value.shape)}")
        bad = ~torch.isfinite(value)
        if bad.any():
            index = tuple(int(i) for i in bad.nonzero()[0])
            raise ValueError(f"policy output {key!r}: plan must be finite, got {value[index].item()} at index {index}")
