"""highway-env scenarios prepared for plan tracking.

Each scenario is a thin subclass of a highway-env environment with three narrow changes, all needed
because the plan-tracking wrapper (:mod:`meanfuser_policy.envs.plan_tracking_env`) drives the ego with
``ContinuousAction`` at 10 Hz and builds its own observation:

1. ``define_spaces`` swaps the configured observation for :class:`NoObservation`: the wrapper renders
   its own BEV, so the pandas-based ``Kinematics`` observation (about 4.6 ms a call) would be waste.
2. ``_rewards`` hands ``None`` to the parent instead of a continuous action. highway-env 1.12.1's merge
   and roundabout rewards compute ``action in [0, 2]``, which raises on an array (already in
   ``reset()``, which calls ``_info`` with a sampled action). A continuous action has no discrete
   lane-change meaning, so ``None`` (no lane-change action) is the faithful stand-in.
3. The intersection env writes jam distance and comfort accelerations onto its *other vehicle class*;
   with the default ``IDMVehicle`` that silently changes every later highway in the same process.
   It gets a private subclass to write on instead.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from gymnasium import spaces
from highway_env.envs.common.observation import ObservationType
from highway_env.envs.highway_env import HighwayEnvFast
from highway_env.envs.intersection_env import IntersectionEnv
from highway_env.envs.merge_env import MergeGenericEnv
from highway_env.envs.roundabout_env import RoundaboutEnv
from highway_env.vehicle.behavior import IDMVehicle

SIMULATION_FREQUENCY = 10
"""Simulation and control frequency of the inner highway-env [Hz] (DESIGN.md section 4)."""

CONTINUOUS_ACTION = {
    "type": "ContinuousAction",
    "acceleration_range": [-8.0, 6.0],  # [m/s^2]: covers IDM's +-6 plus emergency braking
    "steering_range": [-np.pi / 3, np.pi / 3],  # [rad]: IDM vehicles (the experts) steer up to pi/3
    "longitudinal": True,
    "lateral": True,
}


class NoObservation(ObservationType):
    """An empty observation: the plan-tracking wrapper observes the scene itself."""

    def space(self) -> spaces.Space:
        return spaces.Box(0.0, 0.0, shape=(0,), dtype=np.float32)

    def observe(self) -> np.ndarray:
        return np.zeros((0,), dtype=np.float32)


class _PlanTrackingScenario:
    """Mixin with the changes listed in the module docstring. Put it first in the bases."""

    ROUTE_DESTINATION: str | None = None
    """highway-env node the ego is routed to (None: follow the road, no route)."""

    EXPERT_SPEED_CAP: float | None = None
    """Upper bound on the experts' target speed [m/s] on top of the lanes' speed limits (None: none)."""

    def define_spaces(self) -> None:
        super().define_spaces()
        self.observation_type = NoObservation(self)
        self.observation_space = self.observation_type.space()

    def _rewards(self, action: Any) -> dict[str, float]:
        return super()._rewards(None if isinstance(action, np.ndarray) else action)

    def ego_route_destination(self) -> str | None:
        """Destination node of the ego's route, or None where the scenario has no route."""
        return self.ROUTE_DESTINATION


class HighwayScenario(_PlanTrackingScenario, HighwayEnvFast):
    """Multi-lane straight highway (highway-env ``highway-fast-v0``: only ego collisions are checked)."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "action": dict(CONTINUOUS_ACTION),
                "simulation_frequency": SIMULATION_FREQUENCY,
                "policy_frequency": SIMULATION_FREQUENCY,
                "lanes_count": 3,
                "vehicles_count": 20,
                "vehicles_density": 1.0,
                "duration": 1e9,  # [s] the wrapper owns the time limit
                "neighbour_vehicles_connected_lanes": True,
            }
        )
        return config


class MergeScenario(_PlanTrackingScenario, MergeGenericEnv):
    """Highway with an on-ramp merging into the right lane (highway-env ``merge-generic``)."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "action": dict(CONTINUOUS_ACTION),
                "simulation_frequency": SIMULATION_FREQUENCY,
                "policy_frequency": SIMULATION_FREQUENCY,
                "lanes_count": 2,
                "vehicles_count": 6,
                "after_merge_length": 190,
                "neighbour_vehicles_connected_lanes": True,
            }
        )
        return config

    ROAD_BEYOND_GOAL_M = 130.0
    """Road left after the goal [m]. highway-env ends the episode 90 m before the road ends, less than a
    4 s plan at 30 m/s: near the goal every plan ran off the end of the road (DAC 0) and the reference
    planner swerved. With 190 m after the merge the goal stays where highway-env puts it by default
    (x = 370 m) and the road goes on for a whole plan beyond it."""

    def _make_road(self) -> None:
        super()._make_road()
        c = self.config
        road_end = c["before_merge_length"] + c["converge_merge_length"] + c["parallel_merge_length"] + c["after_merge_length"]
        self.end_position = road_end - self.ROAD_BEYOND_GOAL_M


class RoundaboutScenario(_PlanTrackingScenario, RoundaboutEnv):
    """Single-lane-entry roundabout; the ego is routed to the north exit as in highway-env."""

    ROUTE_DESTINATION = "nxs"
    EXPERT_SPEED_CAP = 9.0
    """The ring's lanes carry highway-env's default 20 m/s limit; an IDM ego at 17 m/s (0.6 g on the
    20 m ring) cut the exit corner off the road. Traffic here drives at 8-16 m/s."""

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "action": dict(CONTINUOUS_ACTION),
                "simulation_frequency": SIMULATION_FREQUENCY,
                "policy_frequency": SIMULATION_FREQUENCY,
                "duration": 1e9,
                "neighbour_vehicles_connected_lanes": True,
            }
        )
        return config


class IntersectionIDMVehicle(IDMVehicle):
    """Private class for the intersection's traffic, which the env reconfigures at class level."""


class IntersectionScenario(_PlanTrackingScenario, IntersectionEnv):
    """Four-way unsignalised intersection; the ego is routed to exit ``o1`` (a left turn)."""

    ROUTE_DESTINATION = "o1"

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "action": dict(CONTINUOUS_ACTION),
                "simulation_frequency": SIMULATION_FREQUENCY,
                "policy_frequency": SIMULATION_FREQUENCY,
                "duration": 1e9,
                "destination": cls.ROUTE_DESTINATION,
                "other_vehicles_type": f"{__name__}.IntersectionIDMVehicle",
                "neighbour_vehicles_connected_lanes": True,
            }
        )
        return config


SCENARIOS: dict[str, type] = {
    "highway": HighwayScenario,
    "merge": MergeScenario,
    "roundabout": RoundaboutScenario,
    "intersection": IntersectionScenario,
}
"""Scenario name -> highway-env class. The names are the dataset's ``task`` strings."""

# IDM vehicles on a route warn at every junction where the route and the closest lane disagree for a
# step ("Route ... does not start after current road"); highway-env recovers by itself, so keep it quiet.
logging.getLogger("highway_env.road.road").setLevel(logging.ERROR)
