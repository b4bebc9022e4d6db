"""Recorder throughput benchmark: frames per second with 1 and 2 workers, in one process.

``python -m meanfuser_policy.data.throughput --episodes 10 --duration 30`` records the same highway
episodes once per worker count into temporary datasets (deleted afterwards) and prints a markdown table,
including the time 200 episodes of 30 s would take at that rate (issue 2's bar: under 15 minutes).
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
from pathlib import Path

from meanfuser_policy.data.record import record


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=logging.WARNING)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--duration", type=float, default=30.0)
    p.add_argument("--scenario", default="highway")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = p.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for workers in args.workers:
            summary = record(
                Path(tmp) / f"w{workers}", f"local/w{workers}", [args.scenario], episodes=args.episodes,
                workers=workers, env_config={"duration": args.duration},
            )
            frames_200 = 200 * (summary["frames"] / args.episodes)
            rows.append((workers, summary["frames"], summary["seconds"], summary["frames_per_second"], frames_200 / summary["frames_per_second"] / 60))
    print(f"| workers | frames | seconds | frames/s | 200 x {args.duration:.0f} s episodes [min] |")
    print("|---|---|---|---|---|")
    for w, f, s, fps, minutes in rows:
        print(f"| {w} | {f} | {s:.1f} | {fps:.1f} | {minutes:.1f} |")


if __name__ == "__main__":
    main()
