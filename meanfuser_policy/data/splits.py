"""Train / validation / test splits of the demonstrations, by seed range (documented in datasets/README.md).

A seed fixes an episode completely (traffic, demonstrator style, perturbations), so disjoint seed ranges
give disjoint scenes. Checkpoints are chosen on ``val``; ``test`` is for the final closed-loop numbers.
"""

from __future__ import annotations

SPLIT_SEED_START = {"train": 0, "val": 1_000_000, "test": 2_000_000}
"""First seed of each split."""
SPLIT_SIZE = 1_000_000
"""Seeds per split."""


def split_seeds(split: str, first: int, count: int) -> list[int]:
    """Seeds ``first .. first + count - 1`` of ``split``, validated to stay inside it."""
    if split not in SPLIT_SEED_START:
        raise ValueError(f"split: got {split!r}, expected one of {sorted(SPLIT_SEED_START)}")
    if first < 0 or count < 0 or first + count > SPLIT_SIZE:
        raise ValueError(f"episodes: first={first}, count={count} leave the {split} split of {SPLIT_SIZE} seeds")
    start = SPLIT_SEED_START[split]
    return list(range(start + first, start + first + count))


def split_of_seed(seed: int) -> str:
    """The split a seed belongs to."""
    for split, start in SPLIT_SEED_START.items():
        if start <= seed < start + SPLIT_SIZE:
            return split
    raise ValueError(f"seed: {seed} is in no split ({SPLIT_SEED_START}, {SPLIT_SIZE} seeds each)")
