"""Per-window and per-episode scores of one closed-loop episode of the plan-tracking env.

An episode's 10 Hz trajectory is the reset ``info`` record followed by every valid sub-step of every
step (:mod:`meanfuser_policy.envs.plan_tracking_env`). Window ``k`` starts at plan step ``k`` (sample
``5 k``) and covers the next 4 s (41 samples, fewer at the episode's end). Each window gets the metrics
of :mod:`meanfuser_policy.eval.pdm_metrics`; the episode gets its outcome and averages.

Averages over windows hide a whole-episode failure (a constant-velocity planner crashes in every
episode and still averages about 0.8), so ``episode_pdms`` counts every window a full-length episode
would have had: an episode that ends in a crash or off the road scores 0 for the windows it never
reached. An episode that ends at its goal (merge passed, intersection crossed) or at the time limit is
scored on the windows it started.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from meanfuser_policy.envs.plan_tracking_env import SUBSTEPS
from meanfuser_policy.envs.tracker import PLAN_DT, PLAN_HORIZON_STEPS
from meanfuser_policy.eval import pdm_metrics as pm

SAMPLES_PER_STEP = SUBSTEPS
WINDOW_SAMPLES = PLAN_HORIZON_STEPS * SAMPLES_PER_STEP + 1
HISTORY_SAMPLES = int(round(1.0 / pm.DT))
"""History comfort looks 1 s back."""
TRAJECTORY_KEYS = ("ego_pose", "ego_speed", "ego_corners_on_road", "lane_lateral_offset", "distance_travelled", "others", "others_mask")
WINDOW_METRICS = ("nc", "dac", "ttc", "c", "ep", "lk", "hc", "ec", "pdms", "epdms")


@dataclass
class EpisodeTrajectory:
    """The 10 Hz samples of one episode and its outcome; grow it with :meth:`add`."""

    samples: dict[str, list] = field(default_factory=lambda: {k: [] for k in TRAJECTORY_KEYS})
    crashed: bool = False
    off_road: bool = False
    goal_reached: bool = False
    steps: int = 0

    def add(self, info: dict, is_reset: bool = False) -> None:
        """Append the valid sub-steps of a reset or step ``info``."""
        valid = np.asarray(info["substeps_valid"])
        for key in TRAJECTORY_KEYS:
            self.samples[key].extend(np.asarray(info[key])[valid])
        if not is_reset:
            self.steps += 1
        self.crashed, self.off_road, self.goal_reached = bool(info["crashed"]), bool(info["off_road"]), bool(info["goal_reached"])

    def array(self, key: str) -> np.ndarray:
        return np.stack(self.samples[key])


def window_scores(
    traj: EpisodeTrajectory, k: int, reference_progress: float,
    plans_map: list[np.ndarray] | None = None, ego_size: tuple[float, float] = (5.0, 2.0),
) -> dict[str, float]:
    """Metrics of window ``k``; ``plans_map[k]`` is plan k in the map frame with its start pose, ``(9, 3)``."""
    poses = traj.array("ego_pose")
    start = k * SAMPLES_PER_STEP
    window = slice(start, min(start + WINDOW_SAMPLES, len(poses)))
    crashed = np.zeros(len(poses), dtype=bool)
    crashed[-1] = traj.crashed
    distance = traj.array("distance_travelled")
    nc = pm.no_collision(crashed[window])
    dac = pm.drivable_area_compliance(traj.array("ego_corners_on_road")[window])
    ttc = pm.time_to_collision(poses[window], traj.array("ego_speed")[window], ego_size, traj.array("others")[window], traj.array("others_mask")[window])
    c = pm.comfort(poses[window])
    # A window cut short by the episode's end is compared with the same share of the reference's 4 s.
    covered = (window.stop - start - 1) / (WINDOW_SAMPLES - 1)
    ep = pm.ego_progress(float(distance[window][-1] - distance[window][0]), reference_progress * covered)
    lk = pm.lane_keeping(traj.array("lane_lateral_offset")[window])
    hc = pm.comfort(poses[max(0, start - HISTORY_SAMPLES) : window.stop])
    ec = 1.0 if not plans_map or k == 0 else pm.extended_comfort(plans_map[k - 1], plans_map[k])
    return {
        "nc": nc, "dac": dac, "ttc": ttc, "c": c, "ep": ep, "lk": lk, "hc": hc, "ec": ec,
        "pdms": pm.pdms(nc, dac, ttc, ep, c), "epdms": pm.epdms(nc, dac, ttc, ep, lk, hc, ec),
    }


def episode_metrics(
    traj: EpisodeTrajectory, reference_progress: list[float], duration: float,
    plans_map: list[np.ndarray] | None = None, ego_size: tuple[float, float] = (5.0, 2.0),
) -> dict:
    """Outcome, window averages and the crash-aware ``episode_pdms`` / ``episode_epdms``.

    Args:
        traj: the episode's samples and outcome.
        reference_progress: per plan step, the reference planner's progress over the next 4 s [m].
        duration: the episode time limit [s]: a failed episode is scored over all its windows.
    """
    if len(reference_progress) < traj.steps:
        raise ValueError(f"reference_progress: expected {traj.steps} values (one per step), got {len(reference_progress)}")
    windows = [window_scores(traj, k, reference_progress[k], plans_map, ego_size) for k in range(traj.steps)]
    speeds = traj.array("ego_speed")
    failed = traj.crashed or traj.off_road
    full_windows = max(traj.steps, int(round(duration / PLAN_DT))) if failed else traj.steps
    out = {
        "collision": traj.crashed, "off_road": traj.off_road, "goal_reached": traj.goal_reached,
        "survival_time": traj.steps * PLAN_DT, "distance": float(traj.array("distance_travelled")[-1]),
        "mean_speed": float(speeds.mean()), "windows": len(windows),
    }
    for name in WINDOW_METRICS:
        out[f"mean_{name}"] = float(np.mean([w[name] for w in windows])) if windows else 0.0
    for name in ("pdms", "epdms"):
        out[f"episode_{name}"] = float(sum(w[name] for w in windows) / max(full_windows, 1))
    return out
