"""The benchmark report's figures (matplotlib, no display): quality per method, speed against quality,
and the two sweeps (flow-matching steps N, GMN components K)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SCENARIOS = ("highway", "merge")
FM_STEPS = {"flow_matching_n1": 1, "flow_matching_n2": 2, "flow_matching_n5": 5, "flow_matching_n10": 10}
GMN_K = {"gmn_k2": 2, "meanfuser": 8, "gmn_k16": 16, "gmn_k32": 32}


def _stat(row: dict, scenario: str, key: str) -> tuple[float, float, float] | None:
    v = row["scenarios"][scenario].get(key)
    return None if v is None else (v["mean"], v["low"], v["high"])


def plot_pdms(rows: dict[str, dict], names: list[str], path: Path, labels: dict[str, str]) -> None:
    """Episode PDMS with 95 % intervals and the collision rate, per method and scenario."""
    if not names:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 4, figsize=(15, 0.45 * len(names) + 1.5), sharey=True)
    y = np.arange(len(names))
    for i, sc in enumerate(SCENARIOS):
        for ax, key, title in ((axes[2 * i], "episode_pdms", f"{sc}: episode PDMS"), (axes[2 * i + 1], "collision", f"{sc}: collision rate")):
            stats = [_stat(rows[n], sc, key) for n in names]
            mean = np.array([s[0] for s in stats])
            err = np.array([[s[0] - s[1], s[2] - s[0]] for s in stats]).T
            colors = ["tab:red" if n == "meanfuser" else ("tab:gray" if n in ("reference", "demonstrator", "constant_velocity") else "tab:blue")
                      for n in names]
            ax.barh(y, mean, xerr=err, color=colors, capsize=2)
            ax.set_title(title, fontsize=9)
            ax.grid(axis="x", alpha=0.3)
            if key == "episode_pdms":
                ax.set_xlim(max(0.0, float(np.nanmin(mean)) - 0.1), 1.0)
    axes[0].set_yticks(y, [labels.get(n, n) for n in names], fontsize=7)
    axes[0].invert_yaxis()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_speed_quality(rows: dict[str, dict], speed: dict, path: Path, labels: dict[str, str]) -> None:
    """Planning-head latency (batch 1, log scale) against episode PDMS, one point per measured method."""
    points = [(r["method"], r["head_b1_ms"]) for r in speed["rows"] if r["method"] in rows]
    if not points:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, sc in zip(axes, SCENARIOS):
        for name, ms in points:
            pdms = rows[name]["scenarios"][sc]["episode_pdms"]["mean"]
            ax.scatter(ms, pdms, color="tab:red" if name == "meanfuser" else "tab:blue")
            ax.annotate(labels.get(name, name).split(" (")[0], (ms, pdms), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_xlabel("planning head, batch 1 [ms] (CPU, 2 threads)")
        ax.set_ylabel("episode PDMS")
        ax.set_title(sc)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(rows: dict[str, dict], speed: dict | None, path: Path) -> None:
    """Left: flow-matching inference steps N against episode PDMS (and head latency); right: K against PDMS and D."""
    fm = [(n, FM_STEPS[n]) for n in FM_STEPS if n in rows]
    ks = [(n, GMN_K[n]) for n in GMN_K if n in rows]
    if not fm and not ks:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for sc, style in zip(SCENARIOS, ("o-", "s--")):
        if fm:
            a.plot([n for _, n in fm], [rows[c]["scenarios"][sc]["episode_pdms"]["mean"] for c, _ in fm], style, label=f"{sc} ep. PDMS")
        if ks:
            b.plot([k for _, k in ks], [rows[c]["scenarios"][sc]["episode_pdms"]["mean"] for c, _ in ks], style, label=f"{sc} ep. PDMS")
            d = [rows[c]["scenarios"][sc].get("mean_diversity") for c, _ in ks]
            if all(d):
                b.plot([k for _, k in ks], [x["mean"] for x in d], style, alpha=0.5, label=f"{sc} D")
    if speed and fm:
        by = {r["method"]: r for r in speed["rows"]}
        twin = a.twinx()
        twin.plot([n for c, n in fm if c in by], [by[c]["head_b1_ms"] for c, _ in fm if c in by], "k:", label="head latency")
        twin.set_ylabel("planning head, batch 1 [ms]")
        twin.legend(fontsize=7, loc="lower right")
    a.set_xlabel("flow matching: Euler steps N")
    a.set_xscale("log")
    a.set_xticks([1, 2, 5, 10], ["1", "2", "5", "10"])
    b.set_xlabel("GMN components K")
    b.set_xscale("log", base=2)
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
