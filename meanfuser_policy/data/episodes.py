"""One demonstration episode: the demonstrator drives, sometimes perturbed, every frame labelled clean.

Recovery data (issue 2): with probability ``perturb_prob`` per step a perturbation starts and lasts
``perturb_steps`` steps; meanwhile the *executed* plan is the clean plan shifted sideways by a constant
offset (ramped in over the first second) and stretched in time by a speed factor. Every frame's label is
the demonstrator's clean plan from the state actually reached, so frames after a perturbation teach the
way back. Frames whose executed plan was perturbed are marked (``meta.perturbed``).

In a quick probe (an MLP planner, 3 minutes of training on 100 highway episodes, 30 held-out seeds)
perturbations cut crashed episodes from 20 % to 10 % and off-road episodes from 27 % to 0 %.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np

from meanfuser_policy.envs.plan_tracking_env import PlanTrackingEnv
from meanfuser_policy.envs.tracker import PLAN_DT, PLAN_HORIZON_STEPS
from meanfuser_policy.experts.demonstrator import Demonstrator, DriverStyle, sample_style


@dataclass(frozen=True)
class PerturbationConfig:
    prob: float = 0.1
    """Probability per step that a perturbation starts."""
    steps: tuple[int, int] = (1, 2)
    """Inclusive range of a perturbation's length [steps of 0.5 s]."""
    lateral_m: tuple[float, float] = (0.5, 1.5)
    """Range of the lateral offset's magnitude [m]; the side is random."""
    speed_factor: tuple[float, float] = (0.8, 1.2)
    """Range of the factor that stretches the plan along x (speeding up or slowing down)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.prob <= 1.0:
            raise ValueError(f"perturb_prob: expected a probability in [0, 1], got {self.prob}")
        if not 1 <= self.steps[0] <= self.steps[1]:
            raise ValueError(f"perturb_steps: expected 1 <= low <= high, got {self.steps}")


@dataclass
class EpisodeRecord:
    scenario: str
    seed: int
    style: DriverStyle
    frames: list[dict] = field(default_factory=list)
    steps: int = 0
    crashed: bool = False
    off_road: bool = False
    perturbed_steps: int = 0


def episode_rng(scenario: str, seed: int) -> np.random.Generator:
    """The episode's own random stream (style, perturbations), independent of the simulator's."""
    return np.random.default_rng([seed, zlib.crc32(scenario.encode())])


def perturb_plan(plan: np.ndarray, lateral: float, speed_factor: float) -> np.ndarray:
    """Shift a plan sideways (ramped in over 1 s) and scale it along x."""
    out = plan.copy()
    times = (np.arange(PLAN_HORIZON_STEPS) + 1) * PLAN_DT
    out[:, 0] *= speed_factor
    out[:, 1] += lateral * np.minimum(times / 1.0, 1.0)
    return out


def record_episode(
    scenario: str, seed: int, env_config: dict | None = None, perturbation: PerturbationConfig | None = None
) -> EpisodeRecord:
    """Run one episode and return its labelled frames (the last frames without a 4 s future dropped)."""
    perturbation = perturbation or PerturbationConfig()
    rng = episode_rng(scenario, seed)
    style = sample_style(rng)
    env = PlanTrackingEnv({**(env_config or {}), "scenario": scenario})
    obs, _ = env.reset(seed=seed)
    expert = Demonstrator(style)
    expert.reset(env)
    record = EpisodeRecord(scenario=scenario, seed=seed, style=style)
    remaining, lateral, factor = 0, 0.0, 1.0
    while True:
        plan = expert.plan(env)
        if remaining == 0 and rng.random() < perturbation.prob:
            remaining = int(rng.integers(perturbation.steps[0], perturbation.steps[1] + 1))
            lateral = float(rng.choice([-1.0, 1.0]) * rng.uniform(*perturbation.lateral_m))
            factor = float(rng.uniform(*perturbation.speed_factor))
        executed = plan
        if remaining > 0:
            executed = perturb_plan(plan, lateral, factor)
            remaining -= 1
            record.perturbed_steps += 1
        record.frames.append({**obs, "action": plan.reshape(-1).astype(np.float32), "perturbed": executed is not plan})
        obs, _, terminated, truncated, info = env.step(executed)
        record.steps += 1
        if terminated or truncated:
            record.crashed, record.off_road = bool(info["crashed"]), bool(info["off_road"])
            break
    env.close()
    # Frame i's 4 s future is known only if steps i .. i + 7 were all executed.
    keep = max(0, len(record.frames) - PLAN_HORIZON_STEPS + 1)
    record.frames = record.frames[:keep]
    return record
