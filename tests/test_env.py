import gymnasium as gym
import numpy as np
import pytest

import meanfuser_policy.envs  # noqa: F401  (registers the ids)
from meanfuser_policy.envs import ENV_IDS, OBS_BEV, LABEL_SEMANTIC, OBS_STATE, PlanTrackingEnv
from meanfuser_policy.envs.bev import SEMANTIC_CLASSES


def cruise_plan(speed: float, lateral_per_step: float = 0.0) -> np.ndarray:
    k = np.arange(1, 9)
    return np.stack([speed * 0.5 * k, lateral_per_step * k, np.zeros(8)], axis=1)


def test_registered_ids_make_the_right_scenario():
    env = gym.make(ENV_IDS["merge"], duration=3.0)
    assert env.unwrapped.scenario == "merge"
    assert env.unwrapped.config["duration"] == 3.0


def test_observation_and_info_contract():
    env = PlanTrackingEnv(scenario="highway", duration=0.5)  # one step
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert obs[OBS_BEV].dtype == np.uint8 and obs[OBS_BEV].shape == (128, 64, 3)
    assert obs[LABEL_SEMANTIC].max() < len(SEMANTIC_CLASSES)
    assert obs[OBS_STATE][3:].sum() == 1.0  # one command
    assert obs[OBS_STATE][3 + 1] == 1.0  # the highway goes straight on
    obs, _, terminated, truncated, info = env.step(cruise_plan(25.0).reshape(-1))  # the flat LeRobot action
    assert truncated and not terminated
    assert info["ego_pose"].shape == (5, 3) and info["ego_corners_on_road"].shape == (5, 4)
    assert info["others"].shape == (5, 24, 6) and info["others_mask"].shape == (5, 24)
    assert info["ego_corners_on_road"].all() and not info["crashed"]
    assert np.all(np.diff(info["distance_travelled"]) > 0)


@pytest.mark.parametrize(
    "action, message",
    [(np.zeros((8, 2)), r"action: expected .* shape \(8, 3\)"), (np.full((8, 3), np.nan), "action: plan must be finite")],
)
def test_bad_plans_are_refused_with_the_key_and_value(action, message):
    env = PlanTrackingEnv(scenario="highway")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_bad_config_names_the_field():
    with pytest.raises(ValueError, match="'scenario'.*'parking'"):
        PlanTrackingEnv(scenario="parking")
    with pytest.raises(ValueError, match="unknown keys.*'lanes'"):
        PlanTrackingEnv(lanes=3)


def test_leaving_the_road_ends_the_episode_by_default():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0})
    env.reset(seed=0)
    for _ in range(20):
        _, _, terminated, truncated, info = env.step(cruise_plan(20.0, lateral_per_step=2.0))
        if terminated or truncated:
            break
    assert terminated and info["off_road"] and not info["crashed"]
    assert not info["ego_corners_on_road"][info["substeps_valid"]][-1].all()


def test_off_road_termination_can_be_disabled():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0}, terminate_off_road=False, duration=6.0)
    env.reset(seed=0)
    for _ in range(12):
        _, _, terminated, truncated, info = env.step(cruise_plan(20.0, lateral_per_step=2.0))
        if terminated or truncated:
            break
    assert truncated and info["off_road"]


def test_same_seed_same_rollout():
    def run():
        env = PlanTrackingEnv(scenario="highway", duration=2.0)
        env.reset(seed=11)
        poses = []
        while True:
            _, _, terminated, truncated, info = env.step(cruise_plan(22.0))
            poses.append(info["others"])
            if terminated or truncated:
                return np.stack(poses)

    np.testing.assert_array_equal(run(), run())


def test_bad_tracker_gain_names_the_field():
    with pytest.raises(ValueError, match=r"tracker.min_lookahead: expected >= 0, got -1"):
        PlanTrackingEnv(tracker={"min_lookahead": -1.0})


def test_episode_seeds_are_used_in_turn_then_refused():
    env = PlanTrackingEnv(scenario="highway", episode_seeds=[7, 9])
    _, info = env.reset()
    assert info["episode_seed"] == 7 and env.reset()[1]["episode_seed"] == 9
    reference = PlanTrackingEnv(scenario="highway")
    reference.reset(seed=9)
    assert np.allclose(env.ego.position, reference.ego.position)
    with pytest.raises(RuntimeError, match="all 2 episode_seeds are used up"):
        env.reset()


def test_repeat_last_seed_keeps_a_finished_worker_running():
    env = PlanTrackingEnv(scenario="highway", episode_seeds=[7], repeat_last_seed=True)
    assert [env.reset()[1]["episode_seed"] for _ in range(3)] == [7, 7, 7]
