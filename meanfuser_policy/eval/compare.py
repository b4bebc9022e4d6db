"""Side-by-side table of several evaluated policies: ``python -m meanfuser_policy.eval.compare``.

Reads ``<root>/<policy>/summary.json`` written by :mod:`meanfuser_policy.eval.run` and prints one markdown
table per scenario, a row per policy, means with 95 % intervals.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from meanfuser_policy.eval.summary import TABLE, format_cell


def compare(root: Path, policies: list[str]) -> str:
    summaries = {}
    for policy in policies:
        path = root / policy / "summary.json"
        if not path.exists():
            raise FileNotFoundError(f"--policies: no {path}; run `python -m meanfuser_policy.eval.run --policy {policy} --out {root / policy}` first")
        summaries[policy] = json.loads(path.read_text())["scenarios"]
    scenarios = sorted({s for v in summaries.values() for s in v})
    lines = []
    for scenario in scenarios:
        lines += [f"### {scenario}", "", "| policy | episodes | " + " | ".join(n for _, n in TABLE) + " |", "|---" * (len(TABLE) + 2) + "|"]
        for policy, results in summaries.items():
            summary = results.get(scenario)
            if summary:
                lines.append(f"| {policy} | {summary['episodes']} | " + " | ".join(format_cell(summary.get(k)) for k, _ in TABLE) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--root", type=Path, default=Path("reports/eval"))
    p.add_argument("--policies", nargs="+", default=["reference", "demonstrator", "constant_velocity"])
    args = p.parse_args(argv)
    print(compare(args.root, args.policies))


if __name__ == "__main__":
    main()
