"""A privileged reference planner in the spirit of NAVSIM's PDM-Closed.

PDM-Closed (Dauner et al., 2023) proposes IDM rollouts along centreline proposals at several target
speeds, simulates them, scores each with the PDM score and keeps the best. Here, with the simulator's
exact state available, the proposals are:

1. every target lane in {current, left, right} that exists and is reachable, and
2. every target speed in ``speed_fractions`` times the lane's speed limit (and the scenario's
   ``EXPERT_SPEED_CAP``),

each rolled out 4 s on a copy of the road near the ego (:func:`~meanfuser_policy.envs.sim_copy.copy_road_with_driver`)
with an IDM ego that keeps to its target lane, while the other vehicles react as in the real sim.

Each rollout is scored like PDMS = NC * DAC * (5 TTC + 5 EP + 2 C) / 12 (DESIGN.md section 7):
NC = no ego collision, DAC = the ego centre stays on the road, TTC = the time to collision with the
vehicle ahead stays above ``ttc_threshold``, EP = progress / the best progress of the collision-free
proposals, C = 1 (IDM rollouts are comfortable by construction). A lane change must beat keeping the
lane by ``lane_change_margin``, so the planner does not weave between equal lanes.

Evaluation normalises ego progress by this planner and reports it as the upper reference row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle

from meanfuser_policy.envs.frames import world_to_ego_poses
from meanfuser_policy.envs.road_queries import point_on_road
from meanfuser_policy.envs.plan_tracking_env import SUBSTEPS
from meanfuser_policy.envs.scenarios import SIMULATION_FREQUENCY
from meanfuser_policy.envs.sim_copy import copy_road_with_driver
from meanfuser_policy.envs.tracker import PLAN_HORIZON_STEPS


@dataclass(frozen=True)
class ReferencePlannerConfig:
    speed_fractions: tuple[float, ...] = (0.4, 0.7, 1.0)
    """Target speeds of the proposals as fractions of the lane speed limit (PDM-Closed: 0.2 ... 1.0)."""
    ttc_threshold: float = 0.9
    """Below this time to collision [s] with the vehicle ahead a proposal's TTC term is 0 (NAVSIM)."""
    lane_change_margin: float = 0.02
    """Score a lane change must gain over the best same-lane proposal."""
    decision_period_steps: int = 2
    """Sim steps (10 Hz) between two decisions of the vehicles in a rollout. Deciding (IDM, MOBIL)
    costs 70 % of a rollout; every 0.2 s instead of every 0.1 s made a plan about a third cheaper."""


@dataclass
class _Proposal:
    lane_index: tuple
    speed: float
    poses: np.ndarray
    collided: bool
    off_road: bool
    min_ttc: float
    progress: float


class ReferencePlanner:
    """Scores IDM rollouts at several target lanes and speeds and returns the best as the plan."""

    def __init__(self, config: ReferencePlannerConfig | None = None) -> None:
        self.config = config or ReferencePlannerConfig()

    def reset(self, env) -> None:  # stateless; kept for the expert interface
        pass

    def _candidate_lanes(self, env) -> list:
        ego, network = env.ego, env.road.network
        lanes = [ego.lane_index]
        for side in network.side_lanes(ego.lane_index):
            if network.get_lane(side).is_reachable_from(ego.position):
                lanes.append(side)
        return lanes

    def _rollout(self, env, lane_index, speed: float) -> _Proposal:
        ego = env.ego
        road, driver = copy_road_with_driver(
            env,
            lambda road, ego_copy: IDMVehicle(
                road, ego_copy.position.copy(), heading=ego.heading, speed=ego.speed,
                target_lane_index=lane_index, target_speed=speed, route=env.remaining_route(), enable_lane_change=False,
            ),
        )
        substeps = SUBSTEPS
        poses = np.zeros((PLAN_HORIZON_STEPS, 3))
        off_road, min_ttc, progress = False, np.inf, 0.0
        for k in range(1, PLAN_HORIZON_STEPS * substeps + 1):
            if (k - 1) % self.config.decision_period_steps == 0:
                road.act()
            road.step(1.0 / SIMULATION_FREQUENCY)
            progress += driver.speed / SIMULATION_FREQUENCY
            if driver.crashed:
                break
            if k % substeps == 0:
                poses[k // substeps - 1] = (*driver.position, driver.heading)
                off_road |= not point_on_road(road.network, driver.position)
                front, _ = road.neighbour_vehicles(driver, driver.lane_index)
                if front is not None:
                    gap = driver.lane_distance_to(front) - (driver.LENGTH + front.LENGTH) / 2
                    closing = driver.speed - front.speed
                    if closing > 0:
                        min_ttc = min(min_ttc, max(gap, 0.0) / closing)
        if driver.crashed:  # hold the last pose: the plan is discarded anyway
            last = (*driver.position, driver.heading)
            poses[k // substeps :] = last
        return _Proposal(lane_index, speed, poses, bool(driver.crashed), off_road, float(min_ttc), progress)

    def proposals(self, env) -> list[_Proposal]:
        """Every rolled-out proposal (for inspection and pictures)."""
        ego = env.ego
        out = []
        for lane_index in self._candidate_lanes(env):
            limit = env.road.network.get_lane(lane_index).speed_limit or 30.0
            if env.sim.EXPERT_SPEED_CAP is not None:
                limit = min(limit, env.sim.EXPERT_SPEED_CAP)
            for fraction in self.config.speed_fractions:
                out.append(self._rollout(env, lane_index, fraction * limit))
        return out

    def score(self, proposals: list[_Proposal]) -> np.ndarray:
        """PDMS-like score of each proposal (see the module docstring)."""
        safe = [p.progress for p in proposals if not p.collided and not p.off_road]
        best_progress = max(safe) if safe else max(p.progress for p in proposals)
        scores = []
        for p in proposals:
            multiplier = float(not p.collided) * float(not p.off_road)
            ttc = float(p.min_ttc >= self.config.ttc_threshold)
            ep = 1.0 if best_progress < 5.0 else min(p.progress / best_progress, 1.0)
            scores.append(multiplier * (5 * ttc + 5 * ep + 2 * 1.0) / 12)
        return np.array(scores)

    def plan(self, env) -> np.ndarray:
        """The ``(8, 3)`` ego-frame plan of the best proposal."""
        return self.plan_with_progress(env)[0]

    def plan_with_progress(self, env) -> tuple[np.ndarray, float]:
        """The best proposal's plan and its 4 s progress [m]: the normaliser of ego progress (EP)."""
        proposals = self.proposals(env)
        scores = self.score(proposals)
        current = env.ego.lane_index
        keep = [i for i, p in enumerate(proposals) if p.lane_index == current]
        best = max(range(len(proposals)), key=lambda i: scores[i])
        best_keep = max(keep, key=lambda i: scores[i])
        if scores[best] < scores[best_keep] + self.config.lane_change_margin:
            best = best_keep
        ego = env.ego
        return world_to_ego_poses(proposals[best].poses, ego.position, ego.heading), float(proposals[best].progress)
