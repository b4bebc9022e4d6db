import numpy as np
import pytest

from meanfuser_policy.envs import PlanTrackingEnv
from meanfuser_policy.envs.frames import ego_to_world_poses, world_to_map_poses
from meanfuser_policy.experts.demonstrator import Demonstrator, sample_style


def straight_plan(speed: float) -> np.ndarray:
    t = np.arange(1, 9) * 0.5
    return np.stack([speed * t, np.zeros(8), np.zeros(8)], axis=1)


def test_constant_speed_plan_covers_speed_times_time():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0})
    env.reset(seed=0)
    env.ego.speed = 20.0
    start = env.ego.position.copy()
    for _ in range(4):  # 2 s
        _, _, terminated, _, info = env.step(straight_plan(20.0))
        assert not terminated
    assert np.linalg.norm(env.ego.position - start) == pytest.approx(40.0, abs=0.2)
    assert info["ego_speed"][-1] == pytest.approx(20.0, abs=0.1)
    assert info["lane_lateral_offset"][-1] == pytest.approx(0.0, abs=0.05)


def test_following_the_expert_plan_stays_within_20_cm_after_half_a_second():
    # Measured over 4 seeds x 15 s of highway (issue 2's bar: below 0.2 m 0.5 s later).
    errors = []
    for seed in range(4):
        env = PlanTrackingEnv(scenario="highway", duration=15.0)
        env.reset(seed=seed)
        expert = Demonstrator(sample_style(np.random.default_rng(seed)))
        expert.reset(env)
        while True:
            plan = expert.plan(env)
            target = world_to_map_poses(ego_to_world_poses(plan[0], env.ego.position, env.ego.heading))
            _, _, terminated, truncated, info = env.step(plan)
            errors.append(np.linalg.norm(info["ego_pose"][-1, :2] - target[:2]))
            if terminated or truncated:
                break
    errors = np.array(errors)
    assert np.median(errors) < 0.05
    assert errors.max() < 0.2


def circle_plan(speed: float, radius: float) -> np.ndarray:
    theta = speed * np.arange(1, 9) * 0.5 / radius
    return np.stack([radius * np.sin(theta), radius * (1 - np.cos(theta)), theta], axis=1)


@pytest.mark.parametrize("radius", [20.0, -20.0])
def test_tight_circle_is_followed_without_oscillating(radius):
    # A 20 m radius at 8 m/s turns at 0.4 rad/s: the slip angle matters (a wrong slip model oscillated here).
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0}, terminate_off_road=False, duration=60.0)
    env.reset(seed=0)
    env.ego.speed = 8.0
    for _ in range(8):
        plan = circle_plan(8.0, radius)
        target = world_to_map_poses(ego_to_world_poses(plan[0], env.ego.position, env.ego.heading))
        _, _, _, _, info = env.step(plan)
        assert np.linalg.norm(info["ego_pose"][-1, :2] - target[:2]) < 0.1
    assert np.sign(info["ego_yaw_rate"]).tolist() == [np.sign(radius)] * 5  # turning the planned way
