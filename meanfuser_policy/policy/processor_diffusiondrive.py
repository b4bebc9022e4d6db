"""``make_diffusiondrive_pre_post_processors``: the same pipeline as MeanFuser's (:mod:`processor_meanfuser`)."""

from __future__ import annotations

from meanfuser_policy.policy.processor_meanfuser import make_meanfuser_pre_post_processors as make_diffusiondrive_pre_post_processors

__all__ = ["make_diffusiondrive_pre_post_processors"]
