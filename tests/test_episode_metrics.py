import numpy as np
import pytest

from meanfuser_policy.envs import PlanTrackingEnv
from meanfuser_policy.eval.episode_metrics import EpisodeTrajectory, episode_metrics


def cruise(speed: float, lateral_per_step: float = 0.0) -> np.ndarray:
    k = np.arange(1, 9)
    return np.stack([speed * 0.5 * k, lateral_per_step * k, np.zeros(8)], axis=1)


def drive(env, plan_fn, seed=0):
    _, info = env.reset(seed=seed)
    traj = EpisodeTrajectory()
    traj.add(info, is_reset=True)
    while True:
        _, _, terminated, truncated, info = env.step(plan_fn())
        traj.add(info)
        if terminated or truncated:
            return traj


def test_empty_road_cruise_scores_one():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0}, duration=6.0)
    traj = drive(env, lambda: cruise(25.0))
    assert len(traj.samples["ego_pose"]) == 1 + 12 * 5
    out = episode_metrics(traj, reference_progress=[25.0 * 4] * traj.steps, duration=6.0)
    assert not out["collision"] and out["survival_time"] == 6.0
    assert out["distance"] == pytest.approx(150.0, abs=0.5)
    assert out["mean_pdms"] == pytest.approx(1.0) and out["episode_pdms"] == pytest.approx(1.0)


def test_leaving_the_road_zeroes_the_windows_it_never_reached():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0}, duration=30.0)
    traj = drive(env, lambda: cruise(20.0, lateral_per_step=2.0))
    assert traj.off_road and traj.steps < 10
    out = episode_metrics(traj, reference_progress=[80.0] * traj.steps, duration=30.0)
    assert out["mean_dac"] == 0.0  # every started window saw the exit
    assert out["episode_pdms"] == 0.0 and out["survival_time"] < 5.0


def test_a_crash_scores_zero_in_the_windows_before_it_and_the_windows_never_driven():
    # Constant 30 m/s on a busy highway: this seed rear-ends a slower car after 9 s (18 steps).
    env = PlanTrackingEnv(scenario="highway", duration=30.0, scenario_config={"vehicles_density": 1.5})
    traj = drive(env, lambda: cruise(30.0), seed=3)
    assert traj.crashed and traj.steps == 18
    out = episode_metrics(traj, reference_progress=[120.0] * traj.steps, duration=30.0)
    assert out["mean_nc"] == pytest.approx(1 - 8 / 18)  # the last 8 windows hold the crash
    assert out["episode_pdms"] == pytest.approx(out["mean_pdms"] * 18 / 60)  # 60 windows in 30 s
    assert out["episode_pdms"] < 0.3


def test_missing_reference_progress_is_refused():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"vehicles_count": 0}, duration=1.0)
    traj = drive(env, lambda: cruise(25.0))
    with pytest.raises(ValueError, match="reference_progress: expected 2 values"):
        episode_metrics(traj, reference_progress=[1.0], duration=1.0)
