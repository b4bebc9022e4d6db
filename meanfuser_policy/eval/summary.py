"""Aggregate per-episode rows into means with 95 % intervals, as JSON and a markdown table."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from meanfuser_policy.experts.report import wilson_interval

RATES = ("collision", "off_road", "goal_reached")
TABLE = (
    ("episode_pdms", "ep. PDMS"), ("mean_pdms", "PDMS"), ("mean_epdms", "EPDMS"), ("mean_nc", "NC"), ("mean_dac", "DAC"),
    ("mean_ttc", "TTC"), ("mean_c", "C"), ("mean_ep", "EP"), ("mean_lk", "LK"), ("mean_hc", "HC"), ("mean_ec", "EC"),
    ("collision", "collision"), ("off_road", "off-road"), ("survival_time", "survival [s]"), ("mean_speed", "speed [m/s]"),
    ("mean_diversity", "D"), ("mean_m_dp", "M_DP"),
)


UNIT_INTERVAL = {key for key, _ in TABLE if key.startswith(("mean_", "episode_")) and key != "mean_speed"}


def mean_interval(values: np.ndarray, z: float = 1.96) -> tuple[float, float, float]:
    """Mean and its normal-approximation 95 % interval."""
    values = np.asarray(values, dtype=np.float64)
    mean = float(values.mean())
    half = z * float(values.std(ddof=1)) / np.sqrt(len(values)) if len(values) > 1 else float("nan")
    return mean, mean - half, mean + half


def summarize(rows: list[dict]) -> dict:
    """``{metric: {"mean", "low", "high"}}`` over episodes, plus ``episodes`` and min-L2 coverage shares."""
    out: dict = {"episodes": len(rows)}
    if not rows:
        return out
    for key in rows[0]:
        values = [r[key] for r in rows if key in r]
        if key.startswith("scenes_"):
            out[key] = int(sum(values))
        elif key in RATES:
            k = int(sum(values))
            low, high = wilson_interval(k, len(values))
            out[key] = {"mean": k / len(values), "low": low, "high": high}
        elif key not in ("seed", "min_l2_per_step") and all(isinstance(v, (int, float)) for v in values):
            mean, low, high = mean_interval(values)
            if key in UNIT_INTERVAL:  # scores live in [0, 1]; the normal approximation does not know that
                low, high = max(low, 0.0), min(high, 1.0)
            out[key] = {"mean": mean, "low": low, "high": high}
    per_step = [x for r in rows for x in r.get("min_l2_per_step", [])]
    if per_step:
        for t in (0.2, 0.5):
            out[f"share_min_l2_above_{t}m"] = float(np.mean(np.asarray(per_step) > t))
    return out


def format_cell(stats: dict | None) -> str:
    if not stats:
        return "-"
    return f"{stats['mean']:.3f} [{stats['low']:.3f}, {stats['high']:.3f}]"


def markdown(results: dict[str, dict], policy: str) -> str:
    lines = [f"## {policy}", "", "| scenario | episodes | " + " | ".join(name for _, name in TABLE) + " |", "|---" * (len(TABLE) + 2) + "|"]
    for scenario, summary in results.items():
        lines.append(f"| {scenario} | {summary['episodes']} | " + " | ".join(format_cell(summary.get(key)) for key, _ in TABLE) + " |")
    return "\n".join(lines) + "\n"


def write_summary(results: dict[str, dict], policy: str, out: Path) -> None:
    (out / "summary.json").write_text(json.dumps({"policy": policy, "scenarios": results}, indent=2))
    (out / "summary.md").write_text(markdown(results, policy))
