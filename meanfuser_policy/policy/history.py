"""Observation history per env for the TensorDict faces: the online twin of LeRobot's delta indices.

In training, LeRobot's loader gives a policy its last ``n`` frames and repeats an episode's first frame
before its start. A TorchRL collector steps a batch of envs whose episodes start at different steps;
``EnvHistory`` keeps each env's last values and, where torchrl's ``InitTracker`` flags ``is_init``, lets
that env start again from its current value, exactly like the loader's padding.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

IS_INIT = "is_init"


def episode_starts(td: TensorDictBase, who: str, frames: int) -> torch.Tensor:
    """``(B,)`` bool: where an episode starts in ``td`` (``is_init``); a clear error if it is missing."""
    if IS_INIT not in td.keys():
        raise KeyError(
            f"{who}: this checkpoint sees {frames} frames and needs {IS_INIT!r} to know where episodes start; "
            "add torchrl.envs.InitTracker() to the env"
        )
    return td.get(IS_INIT).reshape(-1).to(torch.bool)


class EnvHistory:
    """``(B, ...)`` current values -> ``(B, n, ...)`` with each env's earlier ones, oldest first."""

    def __init__(self, frames: int) -> None:
        if frames < 1:
            raise ValueError(f"frames: expected >= 1, got {frames}")
        self.frames = frames
        self.reset()

    def reset(self) -> None:
        """Forget every env's history."""
        self._past: torch.Tensor | None = None  # (B, n - 1, ...)

    def __call__(self, value: torch.Tensor, start: torch.Tensor) -> torch.Tensor:
        if self.frames == 1:
            return value[:, None]
        start = start.to(value.device)
        if self._past is None or self._past.shape[0] != value.shape[0] or self._past.shape[2:] != value.shape[1:]:
            start = torch.ones_like(start)  # a new batch of envs: every env starts
            self._past = value[:, None].expand(-1, self.frames - 1, *value.shape[1:]).clone()
        past = torch.where(start.reshape(-1, *([1] * value.ndim)), value[:, None], self._past)
        stacked = torch.cat([past, value[:, None]], dim=1)
        self._past = stacked[:, 1:]
        return stacked
