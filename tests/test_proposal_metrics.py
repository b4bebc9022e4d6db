import numpy as np
import pytest

from meanfuser_policy.envs import PlanTrackingEnv
from meanfuser_policy.eval.proposal_metrics import coverage_summary, diversity, min_l2, proposals_off_road


def lane_plans(offsets) -> np.ndarray:
    t = np.arange(1, 9) * 0.5
    return np.stack([np.stack([20 * t, np.full(8, dy), np.zeros(8)], axis=1) for dy in offsets])


def test_identical_proposals_have_no_diversity():
    assert diversity(lane_plans([0.0, 0.0, 0.0])) == pytest.approx(0.0)


def test_proposals_in_different_lanes_are_fully_diverse():
    assert diversity(lane_plans([-4.0, 0.0, 4.0])) == pytest.approx(1.0)


def test_half_overlapping_pair():
    # Two 5 x 2 boxes shifted 1 m sideways: intersection 5 m^2, union 15 m^2.
    assert diversity(lane_plans([0.0, 1.0])) == pytest.approx(1 - 5 / 15)


def test_min_l2_picks_the_best_proposal_and_coverage_counts_thresholds():
    props = lane_plans([3.0, 0.3, -2.0])
    expert = lane_plans([0.0])[0]
    assert min_l2(props, expert) == pytest.approx(0.3)
    summary = coverage_summary(np.array([0.1, 0.3, 0.7, 0.05]), np.array([False, False, True, False]))
    assert summary["share_min_l2_above_0.2m"] == pytest.approx(0.5)
    assert summary["share_min_l2_above_0.5m"] == pytest.approx(0.25)
    assert summary["scenes_all_proposals_off_road"] == 1


def test_proposals_leaving_the_road_are_flagged_on_the_semantic_label():
    env = PlanTrackingEnv(scenario="highway", scenario_config={"lanes_count": 3})
    obs, _ = env.reset(seed=0)
    lateral = env.ego.lane.width_at(0) * 3 + 10.0  # beyond every lane, on either side
    props = lane_plans([0.0, lateral, -lateral]) * np.array([0.5, 1.0, 1.0])  # slow: stays inside the view
    flags = proposals_off_road(props, obs["observation.bev_semantic"], env.bev_spec)
    assert flags.tolist() == [False, True, True]
