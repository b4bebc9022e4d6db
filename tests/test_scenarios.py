import numpy as np
import pytest
from highway_env.envs.merge_env import MergeGenericEnv
from highway_env.envs.roundabout_env import RoundaboutEnv

from meanfuser_policy.envs.scenarios import CONTINUOUS_ACTION, SCENARIOS, IntersectionIDMVehicle


@pytest.mark.parametrize("raw_env", [MergeGenericEnv, RoundaboutEnv])
def test_highway_env_merge_and_roundabout_crash_with_continuous_actions(raw_env):
    # The bug the scenario subclasses fix: `action in [0, 2]` on an array, already inside reset().
    with pytest.raises(ValueError, match="truth value"):
        raw_env(config={"action": dict(CONTINUOUS_ACTION)}).reset(seed=0)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_resets_and_steps_with_continuous_actions(name):
    env = SCENARIOS[name]()
    obs, info = env.reset(seed=0)
    assert obs.shape == (0,)  # the wrapper observes by itself
    for _ in range(3):
        env.step(np.array([0.1, 0.0]))
    assert np.isfinite(env.vehicle.position).all()


def test_intersection_reconfigures_its_own_vehicle_class_only():
    from highway_env.vehicle.behavior import IDMVehicle

    before = IDMVehicle.DISTANCE_WANTED
    SCENARIOS["intersection"]().reset(seed=0)
    assert IDMVehicle.DISTANCE_WANTED == before
    assert IntersectionIDMVehicle.DISTANCE_WANTED == 7


def test_merge_road_goes_on_for_a_whole_plan_beyond_the_goal():
    # highway-env ends the merge 90 m before its road does: 4 s plans at 30 m/s ran off the end.
    env = SCENARIOS["merge"]()
    env.reset(seed=0)
    lane = env.road.network.get_lane(("c", "d", 0))
    road_end = lane.position(lane.length, 0.0)[0]
    assert env.end_position == pytest.approx(370.0)  # highway-env's default goal
    assert road_end - env.end_position >= 30.0 * 4.0 + 5.0
