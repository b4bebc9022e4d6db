"""Speed of every benchmark method, as ratios to MeanFuser measured in the same process (issue 5).

``python -m meanfuser_policy.benchmark.speed [--device cpu|cuda] [--out reports/benchmark/speed_cpu.json]``

For each method (one per benchmark cell; a seed repeat has its twin's network): parameters, the
planning-head latency at batch 1 (scene encoding given: everything after the encoder), the end-to-end
latency at batch 1 (inputs to plan) and the end-to-end throughput at batch 64 (plans per second). The
methods are timed in interleaved rounds (every measurement once per round, in a random order, each sample
the mean of enough back-to-back calls to fill 50 ms) and each figure is the median over rounds, so a slow
spell of the machine touches every method alike; ratios divide by MeanFuser's figure of the same run.

Networks are built from the cells' configs with random weights and statistics fitted on synthetic
plans: speed does not depend on the weights, and no trained run is needed. LeRobot's diffusion policy
runs its own code: ``_prepare_global_conditioning`` (ResNet-18 per frame) is its encoder,
``conditional_sample`` (its DDPM sampler, 100 U-Net passes by default) its planning head.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import torch
from lerobot.utils.constants import OBS_IMAGES
from tqdm import tqdm

from meanfuser_policy.benchmark.cells import CELLS, SHARED_POLICY, Cell, cell
from meanfuser_policy.envs.plan_tracking_env import OBS_BEV, OBS_STATE
from meanfuser_policy.model.benchmark import synthetic_plans
from meanfuser_policy.model.codec import PLAN_STEPS, POSE_DIM
from meanfuser_policy.policy.configuration_bev_planner import default_input_features, default_output_features

logger = logging.getLogger(__name__)

BASELINE = "meanfuser"


@dataclass
class Timed:
    """One method's network with the three timed calls."""

    name: str
    parameters: int
    inputs: Callable[[int], object]
    """``batch size -> inputs`` of :attr:`encode` (random, on the device)."""
    encode: Callable[[object], object]
    head: Callable[[object], torch.Tensor]
    """Scene encoding -> plans."""
    module: torch.nn.Module
    """The policy timed."""

    def end_to_end(self, inputs) -> torch.Tensor:
        return self.head(self.encode(inputs))


def _cell_fields(c: Cell) -> tuple[Cell, dict]:
    """The cell whose network ``c`` uses, and the config fields it is built with."""
    trained = cell(c.trained_by) if c.trained_by else c
    fields = {**SHARED_POLICY, **trained.policy} if trained.shared else dict(trained.policy)
    return trained, {**fields, **c.eval_overrides}


def _bev_planner(c: Cell, device: str) -> Timed:
    from lerobot.configs import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class

    import lerobot_policy_meanfuser  # noqa: F401  (registers this package's policy types)

    trained, fields = _cell_fields(c)
    config_class, policy_class = PreTrainedConfig.get_choice_class(trained.policy_type), get_policy_class(trained.policy_type)
    torch.manual_seed(0)
    policy = policy_class(config_class(device=device, **fields))
    policy.model.fit_on_plans(synthetic_plans())
    model = policy.to(device).eval().model
    frames = policy.config.bev_history_frames
    _, height, width = policy.config.input_features[OBS_BEV].shape

    def inputs(b: int):
        image = torch.randn(b, 3 * frames, height, width, device=device)
        return image, torch.randn(b, policy.state_dim(), device=device)

    return Timed(c.name, sum(p.numel() for p in policy.parameters()), inputs,
                 lambda x: model.encode_scene(*x), lambda enc: model.plan_from_scene(enc)["action"], policy)


def _lerobot_diffusion(c: Cell, device: str) -> Timed:
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy

    _, fields = _cell_fields(c)
    features = default_input_features()
    config = DiffusionConfig(
        device=device, input_features={OBS_BEV: features[OBS_BEV], OBS_STATE: features[OBS_STATE]},
        output_features={"action": default_output_features()["action"]}, **fields,
    )
    torch.manual_seed(0)
    policy = DiffusionPolicy(config).to(device).eval()
    net = policy.diffusion
    n, (channels, height, width) = config.n_obs_steps, features[OBS_BEV].shape
    state_dim = features[OBS_STATE].shape[0]

    def inputs(b: int):
        return {OBS_STATE: torch.randn(b, n, state_dim, device=device),
                OBS_IMAGES: torch.rand(b, n, 1, channels, height, width, device=device)}

    def head(global_cond: torch.Tensor) -> torch.Tensor:
        actions = net.conditional_sample(global_cond.shape[0], global_cond=global_cond)[:, n - 1]  # the executed one
        return actions.reshape(-1, PLAN_STEPS, POSE_DIM)

    return Timed(c.name, sum(p.numel() for p in policy.parameters()), inputs, net._prepare_global_conditioning, head, policy)


def build(c: Cell, device: str) -> Timed:
    trained = cell(c.trained_by) if c.trained_by else c
    return _lerobot_diffusion(c, device) if trained.policy_type == "diffusion" else _bev_planner(c, device)


def method_cells() -> list[Cell]:
    """One cell per distinct network and inference setting: seed repeats are left out."""
    return [c for c in CELLS if not c.name.endswith("_seed2")]


def _seconds(fn: Callable[[], object], device: str, calls: int = 1) -> float:
    """Mean seconds per call over ``calls`` back-to-back calls."""
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    return (time.perf_counter() - t0) / calls


@torch.no_grad()
def measure(methods: list[Timed], device: str, rounds: int, rounds_b64: int, sample_s: float = 0.05) -> list[dict]:
    """Median seconds of each method's three measurements over interleaved rounds.

    One sample of a measurement is the mean of as many back-to-back calls as fill ``sample_s`` (at least
    one), so millisecond calls are not timed one by one; each round visits the measurements in a fresh
    random order, so no method always follows the heaviest one."""
    jobs = []
    for m in methods:
        x1, x64 = m.inputs(1), m.inputs(64)
        enc1 = m.encode(x1)
        for key, fn in (("head_b1", lambda m=m, e=enc1: m.head(e)), ("end_to_end_b1", lambda m=m, x=x1: m.end_to_end(x)),
                        ("end_to_end_b64", lambda m=m, x=x64: m.end_to_end(x))):
            fn()  # warm-up
            calls = max(1, int(sample_s / max(_seconds(fn, device), 1e-6)))
            jobs.append((m.name, key, fn, calls))
    times: dict[tuple[str, str], list[float]] = {(name, key): [] for name, key, _, _ in jobs}
    order = torch.Generator().manual_seed(0)
    for r in tqdm(range(rounds), desc="speed rounds", unit="round"):
        for i in torch.randperm(len(jobs), generator=order).tolist():
            name, key, fn, calls = jobs[i]
            if key != "end_to_end_b64" or r < rounds_b64:
                times[name, key].append(_seconds(fn, device, calls))
    rows = []
    for m in methods:
        med = {key: statistics.median(times[m.name, key]) for key in ("head_b1", "end_to_end_b1", "end_to_end_b64")}
        rows.append({"method": m.name, "parameters": m.parameters, "head_b1_ms": 1000 * med["head_b1"],
                     "end_to_end_b1_ms": 1000 * med["end_to_end_b1"], "throughput_b64": 64 / med["end_to_end_b64"]})
    return with_ratios(rows)


def with_ratios(rows: list[dict]) -> list[dict]:
    """Latency ratios (method / MeanFuser: > 1 is slower) and the throughput ratio (MeanFuser / method)."""
    base = next(r for r in rows if r["method"] == BASELINE)
    for r in rows:
        r["head_b1_ratio"] = r["head_b1_ms"] / base["head_b1_ms"]
        r["end_to_end_b1_ratio"] = r["end_to_end_b1_ms"] / base["end_to_end_b1_ms"]
        r["throughput_b64_ratio"] = base["throughput_b64"] / r["throughput_b64"]
    return rows


def machine(device: str, threads: int) -> dict:
    info = {"device": device, "torch": torch.__version__, "threads": threads, "python": platform.python_version()}
    if device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name()
    else:
        cpu = [line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name")]
        info["cpu"] = cpu[0] if cpu else platform.processor()
    return info


def markdown(rows: list[dict], meta: dict) -> str:
    where = meta.get("gpu") or f"{meta.get('cpu')}, {meta['threads']} threads"
    lines = [
        f"{where}; torch {meta['torch']}; median of {meta['rounds']} interleaved rounds ({meta['rounds_b64']} at batch 64), "
        "each sample the mean of back-to-back calls filling 50 ms. "
        "Ratios: latency / MeanFuser's (> 1 is slower); throughput: MeanFuser's / the method's (> 1 is slower).", "",
        "| method | parameters | head, batch 1 [ms] | x MeanFuser | end to end, batch 1 [ms] | x MeanFuser | plans/s, batch 64 | MeanFuser x |",
        "|---|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['method']} | {r['parameters']:,} | {r['head_b1_ms']:.2f} | {r['head_b1_ratio']:.2f} | {r['end_to_end_b1_ms']:.2f} | "
        f"{r['end_to_end_b1_ratio']:.2f} | {r['throughput_b64']:.0f} | {r['throughput_b64_ratio']:.2f} |"
        for r in rows
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=2, help="torch CPU threads (the benchmark machine has 2 cores)")
    p.add_argument("--rounds", type=int, default=11)
    p.add_argument("--rounds-b64", type=int, default=3)
    p.add_argument("--methods", nargs="+", default=None, help=f"default: {', '.join(c.name for c in method_cells())}")
    p.add_argument("--out", type=Path, default=None, help="default: reports/benchmark/speed_<device>.json")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    names = args.methods or [c.name for c in method_cells()]
    if BASELINE not in names:
        names = [BASELINE, *names]
    methods = [build(cell(n), args.device) for n in tqdm(names, desc="building", unit="method")]
    rows = measure(methods, args.device, args.rounds, args.rounds_b64)
    meta = {**machine(args.device, args.threads), "rounds": args.rounds, "rounds_b64": args.rounds_b64}
    out = args.out or Path(f"reports/benchmark/speed_{args.device.split(':')[0]}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    out.with_suffix(".md").write_text(markdown(rows, meta))
    print(markdown(rows, meta))
    return {"meta": meta, "rows": rows}


if __name__ == "__main__":
    main()
