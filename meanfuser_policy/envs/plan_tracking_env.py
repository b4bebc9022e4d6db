"""The plan-tracking driving environment: the action is a planned trajectory, one step is 0.5 s.

Observation (a dict with the dataset's keys, :mod:`meanfuser_policy.data.features`):

- ``observation.images.bev``: ``(H, W, 3)`` uint8, highway-env's rendering around the ego, ego heading up;
- ``observation.state``: ``(7,)`` float32 = speed [m/s], longitudinal acceleration [m/s^2],
  yaw rate [rad/s, left positive], driving command one-hot (left, straight, right, unknown);
- ``observation.bev_semantic``: ``(H, W)`` uint8 semantic label from the exact sim state
  (:data:`meanfuser_policy.envs.bev.SEMANTIC_CLASSES`), the map auxiliary head's TRAINING TARGET, not a
  policy input (it is privileged). Its key is under ``observation.*`` because LeRobot's processor
  pipeline drops every other key of a training batch before the policy sees it (``batch_to_transition``
  keeps ``observation.*``, ``action`` and a fixed list of metadata keys), on ``--resume`` too;
  MeanFuserConfig's default ``input_features`` leave it out, so no policy reads it.

Action: ``(8, 3)`` float ego-frame plan (x forward, y left, heading), poses 0.5 s apart; the flattened
``(24,)`` LeRobot action is accepted too. A :class:`~meanfuser_policy.envs.tracker.PlanTracker` turns it
into highway-env ``ContinuousAction`` commands for five 10 Hz simulation steps.

``info`` (what closed-loop metrics need, poses in the right-handed map frame of
:func:`~meanfuser_policy.envs.frames.world_to_map_poses`), ``T = 5`` sub-steps of 0.1 s:
``ego_pose (T, 3)``, ``ego_speed (T,)``, ``ego_acceleration (T,)``, ``ego_yaw_rate (T,)``,
``ego_corners_on_road (T, 4)``, ``lane_id (T,)``, ``lane_lateral_offset (T,)`` [m, left positive],
``distance_travelled (T,)`` [m since reset], ``others (T, N, 6)`` = x, y, heading, speed, length, width
of the ``N = max_other_vehicles`` nearest vehicles with ``others_mask (T, N)``, and the scalars
``crashed``, ``off_road``, ``episode_seed`` (-1 if unseeded), ``goal_reached`` (the scenario's own end: merge passed, intersection exit
reached), ``time`` [s], ``scenario``, and ``substeps_valid (T,)`` (False after an early end; those
records repeat the last valid one). ``reset`` returns the same keys with only the first sub-step valid:
the initial state, so an episode's 10 Hz trajectory is the reset record followed by every valid sub-step.
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from highway_env import utils as hw_utils
from highway_env.vehicle.graphics import VehicleGraphics

from meanfuser_policy.envs.bev import SEMANTIC_CLASSES, BevSpec, rasterize_bev_semantics, render_bev_image
from meanfuser_policy.envs.frames import wrap_angle, world_to_map_poses
from meanfuser_policy.envs.road_queries import COMMANDS, corners_on_road, driving_command, plan_route, remaining_route
from meanfuser_policy.envs.scenarios import SCENARIOS, SIMULATION_FREQUENCY
from meanfuser_policy.envs.tracker import PLAN_DT, PLAN_HORIZON_STEPS, PlanTracker, TrackerGains

OBS_BEV = "observation.images.bev"
OBS_STATE = "observation.state"
LABEL_SEMANTIC = "observation.bev_semantic"
STATE_NAMES = ("speed", "acceleration", "yaw_rate", *(f"command_{c}" for c in COMMANDS))

SUBSTEPS = int(round(PLAN_DT * SIMULATION_FREQUENCY))
"""Simulation steps per env step (5 at 10 Hz)."""

SCENARIO_DURATIONS = {"highway": 30.0, "merge": 20.0, "roundabout": 15.0, "intersection": 15.0}
"""Default episode time limits [s]; merge and intersection usually end earlier at their goal."""


class PlanTrackingEnv(gym.Env):
    """A highway-env scenario driven by ego-frame plans. See the module docstring for the spaces."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    @classmethod
    def default_config(cls) -> dict:
        return {
            "scenario": "highway",  # one of SCENARIOS
            "scenario_config": {},  # highway-env config overrides, e.g. {"lanes_count": 4, "vehicles_density": 1.5}
            "duration": None,  # [s] episode time limit; None: SCENARIO_DURATIONS[scenario]
            "terminate_off_road": True,  # end the episode when the ego's centre leaves every lane
            "bev": {},  # BevSpec fields: height_px, width_px, pixels_per_meter, back_m
            "bev_supersample": 2,  # rendering supersampling factor
            "max_other_vehicles": 24,  # vehicles reported in info["others"]
            "tracker": {},  # TrackerGains fields
            "episode_seeds": None,  # seeds used in turn by resets without a seed (e.g. a collector's)
            "repeat_last_seed": False,  # when episode_seeds run out: False raises, True repeats the last one
        }

    def __init__(self, config: dict | None = None, render_mode: str | None = "rgb_array", **kwargs: Any) -> None:
        self.config = self.default_config()
        self.config.update(config or {})
        self.config.update(kwargs)
        unknown = set(self.config) - set(self.default_config())
        if unknown:
            raise ValueError(f"PlanTrackingEnv config: unknown keys {sorted(unknown)}; expected {sorted(self.default_config())}")
        scenario = self.config["scenario"]
        if scenario not in SCENARIOS:
            raise ValueError(f"PlanTrackingEnv config 'scenario': got {scenario!r}, expected one of {sorted(SCENARIOS)}")
        if self.config["duration"] is None:
            self.config["duration"] = SCENARIO_DURATIONS[scenario]
        if not self.config["duration"] > 0:
            raise ValueError(f"PlanTrackingEnv config 'duration': expected > 0 seconds, got {self.config['duration']}")
        self.scenario = scenario
        self.render_mode = render_mode
        self.bev_spec = BevSpec(**self.config["bev"])
        self.sim = SCENARIOS[scenario](config=copy.deepcopy(self.config["scenario_config"]))
        self._gains = TrackerGains(**self.config["tracker"])
        h, w = self.bev_spec.height_px, self.bev_spec.width_px
        self.observation_space = spaces.Dict(
            {
                OBS_BEV: spaces.Box(0, 255, (h, w, 3), np.uint8),
                OBS_STATE: spaces.Box(-np.inf, np.inf, (len(STATE_NAMES),), np.float32),
                LABEL_SEMANTIC: spaces.Box(0, len(SEMANTIC_CLASSES) - 1, (h, w), np.uint8),
            }
        )
        self.action_space = spaces.Box(-np.inf, np.inf, (PLAN_HORIZON_STEPS, 3), np.float32)
        self.route: list = []
        self.time = 0.0
        self.episode_seed: int | None = None
        self._seed_queue = list(self.config["episode_seeds"] or [])

    # ----------------------------------------------------------------------------------------------
    @property
    def ego(self):
        return self.sim.vehicle

    @property
    def road(self):
        return self.sim.road

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None and self.config["episode_seeds"] is not None:
            if not self._seed_queue:
                if not (self.config["repeat_last_seed"] and self.config["episode_seeds"]):
                    raise RuntimeError(f"PlanTrackingEnv: all {len(self.config['episode_seeds'])} episode_seeds are used up")
                self._seed_queue = [self.config["episode_seeds"][-1]]
            seed = int(self._seed_queue.pop(0))
        self.episode_seed = seed
        super().reset(seed=seed)
        self.sim.reset(seed=seed, options=options)
        self.ego.color = VehicleGraphics.EGO_COLOR
        self.route = plan_route(self.road.network, self.ego.lane_index, self.sim.ego_route_destination())
        self.time = 0.0
        self._distance = 0.0
        self._last_speed = float(self.ego.speed)
        self._last_heading = float(self.ego.heading)
        self._acceleration = 0.0
        self._yaw_rate = 0.0
        self.tracker = PlanTracker(self.ego.LENGTH, self._gains)
        # The same keys and shapes as a step's info, with only the first sub-step valid: the state at reset.
        return self._observe(), self._info([self._record_substep()], goal_reached=False)

    def step(self, action):
        plan = validate_plan(action)
        ego = self.ego
        self.tracker.set_plan(plan, ego.position, ego.heading, ego.speed)
        records = []
        terminated = False
        accel_range = self.sim.action_type.acceleration_range
        steer_range = self.sim.action_type.steering_range
        for k in range(SUBSTEPS):
            accel, steer = self.tracker.control(k / SIMULATION_FREQUENCY, ego.position, ego.heading, ego.speed)
            normalized = np.array(
                [hw_utils.lmap(accel, accel_range, [-1, 1]), hw_utils.lmap(steer, steer_range, [-1, 1])], dtype=np.float64
            )
            _, _, sim_terminated, _, _ = self.sim.step(np.clip(normalized, -1.0, 1.0))
            self._update_kinematics()
            records.append(self._record_substep())
            if sim_terminated or ego.crashed or (self.config["terminate_off_road"] and not ego.on_road):
                terminated = True
                break
        self.time += PLAN_DT
        truncated = not terminated and self.time >= self.config["duration"] - 1e-9
        goal_reached = terminated and sim_terminated and not ego.crashed and ego.on_road
        return self._observe(), 0.0, terminated, truncated, self._info(records, goal_reached)

    def _info(self, records: list[dict], goal_reached: bool) -> dict:
        info = self._stack_records(records)
        info.update(
            crashed=bool(self.ego.crashed), off_road=bool(not self.ego.on_road), goal_reached=bool(goal_reached),
            time=self.time, scenario=self.scenario, episode_seed=-1 if self.episode_seed is None else self.episode_seed,
        )
        return info

    def render(self) -> np.ndarray:
        return render_bev_image(self.road, self.ego, self.bev_spec, self.config["bev_supersample"])

    # ----------------------------------------------------------------------------------------------
    def _update_kinematics(self) -> None:
        dt = 1.0 / SIMULATION_FREQUENCY
        ego = self.ego
        self._acceleration = (float(ego.speed) - self._last_speed) / dt
        # World headings turn clockwise on screen; the ego convention is counter-clockwise.
        self._yaw_rate = -float(wrap_angle(float(ego.heading) - self._last_heading)) / dt
        self._distance += abs(self._last_speed) * dt  # highway-env moves with the speed before the update
        self._last_speed, self._last_heading = float(ego.speed), float(ego.heading)

    def remaining_route(self) -> list | None:
        """The ego's route from the segment it is on (a copy), or None where the scenario has no route."""
        return remaining_route(self.route, self.ego.lane_index) if self.route else None

    def command_index(self) -> int:
        ego = self.ego
        return driving_command(self.road.network, ego.lane_index, self.route, ego.position, ego.heading)

    def _observe(self) -> dict[str, np.ndarray]:
        command = np.zeros(len(COMMANDS), dtype=np.float32)
        command[self.command_index()] = 1.0
        state = np.concatenate([[self.ego.speed, self._acceleration, self._yaw_rate], command]).astype(np.float32)
        return {
            OBS_BEV: self.render(),
            OBS_STATE: state,
            LABEL_SEMANTIC: rasterize_bev_semantics(self.road, self.ego, self.bev_spec),
        }

    def _record_substep(self) -> dict[str, np.ndarray]:
        ego, network = self.ego, self.road.network
        pose = world_to_map_poses(np.array([*ego.position, ego.heading]))
        lane = network.get_lane(ego.lane_index)
        _, lateral = lane.local_coordinates(ego.position)
        n_max = self.config["max_other_vehicles"]
        others = np.zeros((n_max, 6))
        mask = np.zeros(n_max, dtype=bool)
        nearby = sorted((v for v in self.road.vehicles if v is not ego), key=lambda v: np.linalg.norm(v.position - ego.position))
        for i, v in enumerate(nearby[:n_max]):
            others[i, :3] = world_to_map_poses(np.array([*v.position, v.heading]))
            others[i, 3:] = (v.speed, v.LENGTH, v.WIDTH)
            mask[i] = True
        return {
            "ego_pose": pose,
            "ego_speed": float(ego.speed),
            "ego_acceleration": self._acceleration,
            "ego_yaw_rate": self._yaw_rate,
            "ego_corners_on_road": corners_on_road(network, ego.position, ego.heading, ego.LENGTH, ego.WIDTH),
            "lane_id": int(ego.lane_index[2]),
            "lane_lateral_offset": -float(lateral),
            "distance_travelled": self._distance,
            "others": others,
            "others_mask": mask,
        }

    @staticmethod
    def _stack_records(records: list[dict]) -> dict[str, np.ndarray]:
        """Stack sub-step records to ``(T, ...)``, padding an early stop by repeating the last record."""
        padded = records + [records[-1]] * (SUBSTEPS - len(records))
        out = {key: np.stack([np.asarray(r[key]) for r in padded]) for key in records[0]}
        out["substeps_valid"] = np.arange(SUBSTEPS) < len(records)
        return out


def validate_plan(action: Any) -> np.ndarray:
    """Check and reshape an action to the ``(8, 3)`` plan, or raise naming the problem."""
    plan = np.asarray(action, dtype=np.float64)
    if plan.shape == (PLAN_HORIZON_STEPS * 3,):
        plan = plan.reshape(PLAN_HORIZON_STEPS, 3)
    if plan.shape != (PLAN_HORIZON_STEPS, 3):
        raise ValueError(f"action: expected an ego-frame plan of shape ({PLAN_HORIZON_STEPS}, 3) or ({PLAN_HORIZON_STEPS * 3},), got {plan.shape}")
    if not np.isfinite(plan).all():
        bad = np.argwhere(~np.isfinite(plan))[0]
        raise ValueError(f"action: plan must be finite, got {plan[tuple(bad)]} at index {tuple(int(i) for i in bad)}")
    return plan
