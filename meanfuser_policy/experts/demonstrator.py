"""The demonstrator: an IDM + MOBIL driver with a randomised style, planning by lookahead rollout.

Each plan is the demonstrator's own future: the road near the ego is copied
(:func:`~meanfuser_policy.envs.sim_copy.copy_road_with_driver`), the ego's copy is replaced by a
:class:`StyledIDMVehicle` with the episode's :class:`DriverStyle`, the copy is simulated 4 s at 10 Hz with
every other vehicle reacting as it would, and the ego copy's poses at 0.5 s, ..., 4.0 s, in the current ego
frame, are the plan. Because the plan is re-derived from the state actually reached, it is also the
clean label of a perturbed frame (the recorder's recovery data).

The lane-change decision persists between plans: MOBIL's target lane and timer are carried over from
the rollout's state after 0.5 s, the time the env executes before the next plan.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle

from meanfuser_policy.envs.frames import world_to_ego_poses
from meanfuser_policy.envs.plan_tracking_env import SUBSTEPS
from meanfuser_policy.envs.scenarios import SIMULATION_FREQUENCY
from meanfuser_policy.envs.sim_copy import copy_road_with_driver
from meanfuser_policy.envs.tracker import PLAN_HORIZON_STEPS


@dataclass(frozen=True)
class DriverStyle:
    """IDM + MOBIL parameters of one demonstration episode (recorded as episode metadata)."""

    desired_speed: float = 25.0  # [m/s] IDM target speed (capped by the lane's speed limit)
    time_headway: float = 1.5  # [s] IDM desired time gap
    min_gap: float = 10.0  # [m] IDM jam distance (bumper to bumper plus a length)
    comfort_accel: float = 3.0  # [m/s^2] IDM maximum acceleration
    comfort_brake: float = 5.0  # [m/s^2] IDM comfortable deceleration (positive)
    politeness: float = 0.0  # [] MOBIL politeness
    lane_change_gain: float = 0.2  # [m/s^2] MOBIL minimum acceleration gain to change lanes
    max_imposed_braking: float = 2.0  # [m/s^2] MOBIL safety limit on the new follower's braking

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def as_array(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in self.names()], dtype=np.float32)

    def as_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


STYLE_RANGES: dict[str, tuple[float, float]] = {
    "desired_speed": (20.0, 31.0),
    "time_headway": (1.0, 2.2),
    "min_gap": (8.0, 14.0),
    "comfort_accel": (1.5, 3.5),
    "comfort_brake": (3.0, 5.0),
    "politeness": (0.0, 0.5),
    "lane_change_gain": (0.05, 0.6),
    "max_imposed_braking": (1.0, 2.5),
}
"""Uniform sampling ranges of :class:`DriverStyle`, from conservative to aggressive."""


def sample_style(rng: np.random.Generator) -> DriverStyle:
    """Draw a style with every parameter uniform in :data:`STYLE_RANGES`."""
    return DriverStyle(**{name: float(rng.uniform(*STYLE_RANGES[name])) for name in DriverStyle.names()})


class StyledIDMVehicle(IDMVehicle):
    """An ``IDMVehicle`` whose IDM/MOBIL constants come from a :class:`DriverStyle` (instance attributes)."""

    def apply_style(self, style: DriverStyle) -> StyledIDMVehicle:
        self.target_speed = style.desired_speed
        self.TIME_WANTED = style.time_headway
        self.DISTANCE_WANTED = style.min_gap
        self.COMFORT_ACC_MAX = style.comfort_accel
        self.COMFORT_ACC_MIN = -style.comfort_brake
        self.POLITENESS = style.politeness
        self.LANE_CHANGE_MIN_ACC_GAIN = style.lane_change_gain
        self.LANE_CHANGE_MAX_BRAKING_IMPOSED = style.max_imposed_braking
        return self


def rollout_poses(road, vehicle, steps: int = PLAN_HORIZON_STEPS, on_step=None) -> np.ndarray:
    """Simulate ``road`` for ``steps`` plan intervals at 10 Hz; world poses ``(steps, 3)`` of ``vehicle``.

    ``on_step(k)`` is called after every simulation step ``k`` (1-based), e.g. to read a state mid-way.
    """
    substeps = SUBSTEPS
    poses = np.zeros((steps, 3))
    for k in range(1, steps * substeps + 1):
        road.act()
        road.step(1.0 / SIMULATION_FREQUENCY)
        if on_step is not None:
            on_step(k)
        if k % substeps == 0:
            poses[k // substeps - 1] = (*vehicle.position, vehicle.heading)
    return poses


class Demonstrator:
    """Plans like an IDM + MOBIL driver of one :class:`DriverStyle`. Call :meth:`reset`, then :meth:`plan` every step."""

    YIELD_SPEED_FACTORS = (1.0, 0.5, 0.0)
    """Desired-speed factors tried in turn until the lookahead rollout is collision-free."""

    def __init__(self, style: DriverStyle | None = None) -> None:
        self.style = style or DriverStyle()
        self._target_lane_index = None
        self._timer = None

    def reset(self, env) -> None:
        self._target_lane_index = env.ego.lane_index
        self._timer = None

    def _rollout(self, env, target, speed_factor: float):
        """One lookahead rollout with the desired speed scaled by ``speed_factor``."""
        ego = env.ego

        def make_driver(road, ego_copy) -> StyledIDMVehicle:
            driver = StyledIDMVehicle(
                road, ego_copy.position.copy(), heading=ego.heading, speed=ego.speed,
                target_lane_index=target, route=env.remaining_route(), timer=self._timer,
            ).apply_style(self.style)
            if env.sim.EXPERT_SPEED_CAP is not None:
                driver.target_speed = min(driver.target_speed, env.sim.EXPERT_SPEED_CAP)
            driver.target_speed *= speed_factor
            return driver

        road, driver = copy_road_with_driver(env, make_driver)
        memory = {}

        def remember(k: int) -> None:
            if k == SUBSTEPS:
                memory.update(target=driver.target_lane_index, timer=driver.timer)

        poses = rollout_poses(road, driver, on_step=remember)
        return poses, bool(driver.crashed), memory

    def plan(self, env) -> np.ndarray:
        """The ``(8, 3)`` ego-frame plan from the env's current state; advances the lane-change memory.

        The driver looks before it goes: if its own 4 s rollout ends in a collision, it tries the
        slower targets of :attr:`YIELD_SPEED_FACTORS` (down to stopping) and keeps the first that is
        collision-free. IDM + MOBIL alone has no notion of yielding at a roundabout entry or crossing.
        """
        ego = env.ego
        target = self._target_lane_index or ego.lane_index
        if not env.road.network.get_lane(target).is_reachable_from(ego.position) and target[:2] != ego.lane_index[:2]:
            target = ego.lane_index
        first = None
        for factor in self.YIELD_SPEED_FACTORS:
            poses, crashed, memory = self._rollout(env, target, factor)
            first = first or (poses, memory)
            if not crashed:
                break
        else:  # every option collides: drive as the style says
            poses, memory = first
        self._target_lane_index, self._timer = memory["target"], memory["timer"]
        return world_to_ego_poses(poses, ego.position, ego.heading)
