import numpy as np
import pytest

from meanfuser_policy.envs.frames import (
    ego_to_world_poses,
    world_to_ego_points,
    world_to_ego_poses,
    world_to_map_poses,
)


def test_point_ahead_and_left_of_an_ego_heading_east():
    # highway-env world: y points down the screen, so "up the screen" (y = -1) is the left of an ego heading +x.
    ego = np.array([10.0, 5.0])
    assert world_to_ego_points(np.array([13.0, 5.0]), ego, 0.0) == pytest.approx([3.0, 0.0])
    assert world_to_ego_points(np.array([10.0, 4.0]), ego, 0.0) == pytest.approx([0.0, 1.0])


def test_heading_down_the_screen_is_a_right_turn():
    # World heading +pi/2 points down the screen: for an ego heading east that vehicle faces its right.
    pose = world_to_ego_poses(np.array([0.0, 0.0, np.pi / 2]), np.zeros(2), 0.0)
    assert pose[2] == pytest.approx(-np.pi / 2)


def test_rotated_ego_sees_its_forward_axis_as_x():
    heading = 0.7
    ahead = np.array([np.cos(heading), np.sin(heading)]) * 4.0
    assert world_to_ego_points(ahead, np.zeros(2), heading) == pytest.approx([4.0, 0.0], abs=1e-9)


def test_round_trip_world_ego_world():
    rng = np.random.default_rng(0)
    poses = np.concatenate([rng.normal(size=(20, 2)) * 50, rng.uniform(-np.pi, np.pi, (20, 1))], axis=1)
    ego, heading = np.array([3.0, -7.0]), 2.5
    back = ego_to_world_poses(world_to_ego_poses(poses, ego, heading), ego, heading)
    assert back[:, :2] == pytest.approx(poses[:, :2])
    assert np.allclose(np.angle(np.exp(1j * (back[:, 2] - poses[:, 2]))), 0.0, atol=1e-9)


def test_map_frame_flips_y_and_heading():
    assert world_to_map_poses(np.array([1.0, 2.0, 0.3])) == pytest.approx([1.0, -2.0, -0.3])


def test_ego_to_map_agrees_with_the_world_round_trip():
    from meanfuser_policy.envs.frames import ego_to_map_poses

    ego_world, heading = np.array([5.0, 3.0]), 0.4
    plan = np.array([[10.0, 1.0, 0.1], [20.0, 3.0, 0.2]])
    via_world = world_to_map_poses(ego_to_world_poses(plan, ego_world, heading))
    ego_map = world_to_map_poses(np.array([*ego_world, heading]))
    assert ego_to_map_poses(plan, ego_map) == pytest.approx(via_world)
