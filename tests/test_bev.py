import numpy as np

from meanfuser_policy.envs import PlanTrackingEnv
from meanfuser_policy.envs.bev import SEMANTIC_CLASSES, BevSpec

EGO = SEMANTIC_CLASSES.index("ego")


def test_ego_box_sits_where_the_spec_says():
    spec = BevSpec()
    env = PlanTrackingEnv(scenario="highway")
    obs, _ = env.reset(seed=0)
    rows, cols = np.nonzero(obs["observation.bev_semantic"] == EGO)
    # 5 m x 2 m at 1.28 px/m, centred 25 m above the bottom edge, heading up.
    assert abs(rows.mean() - spec.front_m * spec.pixels_per_meter) < 1.0
    assert abs(cols.mean() - spec.width_px / 2) < 1.0
    assert np.ptp(rows) > np.ptp(cols)  # longer along the heading


def test_highway_label_has_road_lines_and_vehicles_and_the_image_is_not_black():
    env = PlanTrackingEnv(scenario="highway")
    obs, _ = env.reset(seed=0)
    counts = np.bincount(obs["observation.bev_semantic"].ravel(), minlength=len(SEMANTIC_CLASSES))
    assert all(counts[SEMANTIC_CLASSES.index(c)] > 0 for c in ("off_road", "road", "lane_line", "vehicle", "ego"))
    image = obs["observation.images.bev"]
    assert image.std() > 10 and image.mean() > 40


def test_label_follows_the_ego_heading_on_a_roundabout():
    env = PlanTrackingEnv(scenario="roundabout")
    obs, _ = env.reset(seed=0)
    label = obs["observation.bev_semantic"]
    spec = env.bev_spec
    ego_row, ego_col = int(spec.front_m * spec.pixels_per_meter), spec.width_px // 2
    # The entry lane runs along the ego's heading: road just ahead of the ego box.
    assert label[ego_row - 8, ego_col] in (SEMANTIC_CLASSES.index("road"), SEMANTIC_CLASSES.index("lane_line"))
