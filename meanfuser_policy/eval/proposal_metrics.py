"""Metrics of the K proposals of one plan (DESIGN.md section 7; MeanFuser paper, Table 3).

Shapes: ``proposals (K, 8, 3)`` ego-frame plans; ``expert_plan (8, 3)`` the demonstrator's plan from the
same state; ego box ``(length, width)``.

- Diversity ``D = 1 - mean_t( area(intersection of the K ego boxes at t) / area(union) )``: 0 when all
  proposals coincide, 1 when no two boxes at the same time overlap in a common area.
- ``M_DP = D * PDMS``.
- Coverage: ``min_k mean_t ||proposal_k(t) - expert(t)||``; a scene counts as uncovered above 0.2 m / 0.5 m.
- A scene where every proposal leaves the road: :func:`proposals_off_road` tests each proposal's poses
  against the semantic label of the plan-time state (exact sim geometry in the ego frame); poses beyond
  the label's view (more than 75 m ahead by default) cannot be tested and count as on the road.
"""

from __future__ import annotations

import numpy as np
import shapely

from meanfuser_policy.envs.bev import SEMANTIC_CLASSES, BevSpec
from meanfuser_policy.envs.frames import box_corners

_ON_ROAD = [SEMANTIC_CLASSES.index(c) for c in ("road", "lane_line", "vehicle", "ego")]

COVERAGE_THRESHOLDS = (0.2, 0.5)
"""Min-L2 thresholds of the coverage shares [m]."""


def diversity(proposals: np.ndarray, ego_size: tuple[float, float] = (5.0, 2.0)) -> float:
    """D in [0, 1] over the K proposals ``(K, T, 3)``."""
    length, width = ego_size
    ratios = []
    for t in range(proposals.shape[1]):
        boxes = shapely.polygons([box_corners(p[t, :2], p[t, 2], length, width) for p in proposals])
        union = shapely.union_all(boxes).area
        inter = shapely.intersection_all(boxes).area
        ratios.append(inter / union if union > 0 else 1.0)
    return float(1.0 - np.mean(ratios))


def min_l2(proposals: np.ndarray, expert_plan: np.ndarray) -> float:
    """Smallest mean position error of any proposal to the expert plan [m]."""
    errors = np.linalg.norm(proposals[:, :, :2] - expert_plan[None, :, :2], axis=-1).mean(axis=1)
    return float(errors.min())


def coverage_summary(min_l2_per_scene: np.ndarray, all_off_road: np.ndarray) -> dict[str, float]:
    """Shares of scenes whose best proposal misses the expert by more than each threshold, and the off-road count."""
    out = {f"share_min_l2_above_{t}m": float(np.mean(np.asarray(min_l2_per_scene) > t)) for t in COVERAGE_THRESHOLDS}
    out["scenes_all_proposals_off_road"] = int(np.sum(all_off_road))
    out["scenes"] = int(len(min_l2_per_scene))
    return out


def proposals_off_road(proposals: np.ndarray, label: np.ndarray, spec: BevSpec) -> np.ndarray:
    """``(K,)`` flags: proposal k has a pose on an off-road pixel of the ``(H, W)`` semantic label."""
    px = np.floor(spec.ego_to_pixels(proposals[..., :2])).astype(int)  # (K, T, 2) as (col, row)
    inside = (px[..., 0] >= 0) & (px[..., 0] < spec.width_px) & (px[..., 1] >= 0) & (px[..., 1] < spec.height_px)
    cols, rows = np.clip(px[..., 0], 0, spec.width_px - 1), np.clip(px[..., 1], 0, spec.height_px - 1)
    off = ~np.isin(label[rows, cols], _ON_ROAD) & inside
    return off.any(axis=1)
