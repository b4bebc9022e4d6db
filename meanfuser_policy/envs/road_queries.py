"""Read-only questions about a highway-env road: routes, driving commands, on-road tests.

Shared by the plan-tracking env, the experts and the recorder, so each question has one answer.
"""

from __future__ import annotations

import numpy as np

from meanfuser_policy.envs.frames import box_corners, wrap_angle

COMMANDS = ("left", "straight", "right", "unknown")
"""Driving commands, in one-hot order (NAVSIM's set)."""

COMMAND_LOOKAHEAD_M = 40.0
"""Distance along the route at which the road heading decides the command [m]."""
COMMAND_TURN_THRESHOLD = 0.35
"""Heading change along the route beyond which the command is a turn [rad] (about 20 deg)."""

_FIXED_RNG = np.random.RandomState(0)  # next_lane draws only where a road forks with no route


def plan_route(network, lane_index, destination: str | None) -> list:
    """highway-env's ``ControlledVehicle.plan_route_to``, for an ego that is a plain ``Vehicle``."""
    if destination is None:
        return []
    try:
        path = network.shortest_path(lane_index[1], destination)
    except KeyError:
        path = []
    return [lane_index] + [(path[i], path[i + 1], None) for i in range(len(path) - 1)]


def remaining_route(route: list, lane_index) -> list:
    """The part of ``route`` from the segment the ego is on (a copy: highway-env pops routes)."""
    for i, segment in enumerate(route):
        if segment[:2] == lane_index[:2]:
            return list(route[i:])
    # At a junction the closest lane may be a connecting lane that leads into the route.
    for i, segment in enumerate(route):
        if segment[0] == lane_index[1]:
            return [lane_index] + list(route[i:])
    return list(route)


def lane_heading_ahead(network, lane_index, route: list, position: np.ndarray, distance: float) -> float | None:
    """World heading of the road ``distance`` metres ahead along the route (or the road), None past its end."""
    route = remaining_route(route, lane_index) if route else None
    lane = network.get_lane(lane_index)
    remaining = lane.local_coordinates(position)[0] + distance
    for _ in range(16):
        if remaining <= lane.length:
            return float(lane.heading_at(max(remaining, 0.0)))
        remaining -= lane.length
        next_index = network.next_lane(lane_index, route=route, position=lane.position(lane.length, 0.0), np_random=_FIXED_RNG)
        if next_index is None or next_index[:2] == lane_index[:2]:
            return None
        lane_index, lane = next_index, network.get_lane(next_index)
    return None


def driving_command(network, lane_index, route: list, position: np.ndarray, heading: float) -> int:
    """Index into :data:`COMMANDS` from the heading change of the road ahead (ego convention: left > 0)."""
    ahead = lane_heading_ahead(network, lane_index, route, position, COMMAND_LOOKAHEAD_M)
    if ahead is None:
        return COMMANDS.index("unknown")
    turn = float(wrap_angle(heading - ahead))  # world headings turn clockwise; ego left is positive
    if turn > COMMAND_TURN_THRESHOLD:
        return COMMANDS.index("left")
    if turn < -COMMAND_TURN_THRESHOLD:
        return COMMANDS.index("right")
    return COMMANDS.index("straight")


def point_on_road(network, point: np.ndarray) -> bool:
    """Whether a world point lies on any lane (highway-env's ``on_lane`` of the closest lane)."""
    lane = network.get_lane(network.get_closest_lane_index(point))
    return bool(lane.on_lane(point))


def corners_on_road(network, position: np.ndarray, heading: float, length: float, width: float) -> np.ndarray:
    """On-road flags ``(4,)`` of the four corners of a world-frame box."""
    return np.array([point_on_road(network, c) for c in box_corners(position, heading, length, width)])
