"""Cheap copies of a highway-env road for lookahead rollouts (experts, reference planner).

A full ``copy.deepcopy`` of the env copies the road network and every vehicle on a 10 km highway.
A rollout only needs the vehicles near the ego: limiting the copy to those from ``behind`` metres
behind to ``ahead`` metres ahead cut the cost of one 4 s expert rollout from about 0.15 s to 0.03 s
(issue 2 notes). The road network is shared, never copied: rollouts do not modify it.
"""

from __future__ import annotations

import copy

import numpy as np
from highway_env.road.road import Road

LOOKAHEAD_BEHIND_M = 80.0
"""Vehicles kept behind the ego in a lookahead copy [m]."""
LOOKAHEAD_AHEAD_M = 150.0
"""Vehicles kept ahead of the ego in a lookahead copy [m]."""


def copy_road_near(road: Road, ego, behind: float = LOOKAHEAD_BEHIND_M, ahead: float = LOOKAHEAD_AHEAD_M) -> tuple[Road, object]:
    """Copy ``road`` with only the vehicles near ``ego``; returns the copy and the ego's copy.

    "Near" is measured along the ego's heading (behind/ahead) and within ``ahead`` metres overall, which
    also covers curved roads (roundabout) where the longitudinal coordinate bends.
    """
    memo: dict[int, object] = {id(road.network): road.network}
    for lane in road.network.lanes_list():
        memo[id(lane)] = lane
    forward = np.array([np.cos(ego.heading), np.sin(ego.heading)])
    keep = []
    for v in road.vehicles:
        d = v.position - ego.position
        along = float(d @ forward)
        if v is ego or (-behind <= along <= ahead and np.linalg.norm(d) <= ahead):
            keep.append(v)
    new_road = Road(network=road.network, vehicles=[], road_objects=[], np_random=copy.deepcopy(road.np_random), record_history=False)
    new_road.neighbour_vehicles_connected_lanes = getattr(road, "neighbour_vehicles_connected_lanes", False)
    memo[id(road)] = new_road
    new_road.vehicles = [copy.deepcopy(v, memo) for v in keep]
    new_road.objects = [copy.deepcopy(o, memo) for o in road.objects]
    ego_copy = new_road.vehicles[keep.index(ego)]
    return new_road, ego_copy


def copy_road_with_driver(env, make_driver) -> tuple[Road, object]:
    """Copy the road near ``env.ego`` and put ``make_driver(road_copy, ego_copy)`` in the ego's place.

    The experts plan by rolling such a copy forward with their own driver model as the ego.
    """
    road, ego_copy = copy_road_near(env.road, env.ego)
    driver = make_driver(road, ego_copy)
    road.vehicles[road.vehicles.index(ego_copy)] = driver
    return road, driver
