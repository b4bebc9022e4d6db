"""Frame conversions between highway-env's world frame and the ego frame (DESIGN.md section 3).

highway-env's world frame has x to the right and y pointing *down* the screen, with headings measured
from +x towards +y (clockwise on screen). The project's ego frame is right-handed: x forward, y to the
ego's left, heading counter-clockwise, metres and radians. Every conversion between the two lives in
this module; nothing else flips a y axis or rotates a point.

Shapes: points are ``(..., 2)`` arrays, poses are ``(..., 3)`` arrays of ``(x, y, heading)``.
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to ``[-pi, pi)``."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def world_to_ego_points(points: np.ndarray, ego_position: np.ndarray, ego_heading: float) -> np.ndarray:
    """World points ``(..., 2)`` to the ego frame of a vehicle at ``ego_position`` with ``ego_heading``.

    The world heading ``h`` of highway-env is ``-h`` in a y-up frame, so the ego's forward axis is
    ``(cos h, sin h)`` in world coordinates and its left axis is ``(sin h, -cos h)``.
    """
    d = np.asarray(points, dtype=np.float64) - np.asarray(ego_position, dtype=np.float64)
    c, s = np.cos(ego_heading), np.sin(ego_heading)
    x = d[..., 0] * c + d[..., 1] * s
    y = d[..., 0] * s - d[..., 1] * c
    return np.stack([x, y], axis=-1)


def ego_to_world_points(points: np.ndarray, ego_position: np.ndarray, ego_heading: float) -> np.ndarray:
    """Inverse of :func:`world_to_ego_points`."""
    p = np.asarray(points, dtype=np.float64)
    c, s = np.cos(ego_heading), np.sin(ego_heading)
    wx = p[..., 0] * c + p[..., 1] * s
    wy = p[..., 0] * s - p[..., 1] * c
    return np.stack([wx, wy], axis=-1) + np.asarray(ego_position, dtype=np.float64)


def world_to_ego_poses(poses: np.ndarray, ego_position: np.ndarray, ego_heading: float) -> np.ndarray:
    """World poses ``(..., 3)`` to ego-frame poses; the heading flips sign with the y axis."""
    poses = np.asarray(poses, dtype=np.float64)
    xy = world_to_ego_points(poses[..., :2], ego_position, ego_heading)
    heading = wrap_angle(ego_heading - poses[..., 2])
    return np.concatenate([xy, heading[..., None]], axis=-1)


def ego_to_world_poses(poses: np.ndarray, ego_position: np.ndarray, ego_heading: float) -> np.ndarray:
    """Inverse of :func:`world_to_ego_poses`."""
    poses = np.asarray(poses, dtype=np.float64)
    xy = ego_to_world_points(poses[..., :2], ego_position, ego_heading)
    heading = wrap_angle(ego_heading - poses[..., 2])
    return np.concatenate([xy, heading[..., None]], axis=-1)


def world_to_map_poses(poses: np.ndarray) -> np.ndarray:
    """World poses to the right-handed *map* frame (world with y flipped), used in ``info``.

    Metrics work in the map frame so that yaw rates and lateral accelerations have the usual signs.
    """
    poses = np.asarray(poses, dtype=np.float64)
    return np.stack([poses[..., 0], -poses[..., 1], wrap_angle(-poses[..., 2])], axis=-1)


def box_corners(center: np.ndarray, heading: float, length: float, width: float) -> np.ndarray:
    """Corners ``(4, 2)`` of a box in the frame of ``center``/``heading``: front-left, front-right, rear-right, rear-left.

    Works in any frame: "left" is the ``+90 deg`` side of the heading in that frame.
    """
    c, s = np.cos(heading), np.sin(heading)
    fwd = np.array([c, s]) * length / 2
    side = np.array([-s, c]) * width / 2
    center = np.asarray(center, dtype=np.float64)
    return np.stack([center + fwd + side, center + fwd - side, center - fwd - side, center - fwd + side])


def ego_to_map_poses(poses: np.ndarray, ego_map_pose: np.ndarray) -> np.ndarray:
    """Ego-frame poses ``(..., 3)`` to the map frame, given the ego's map-frame pose ``(3,)``.

    Both frames are right-handed, so this is a plain rotation by the ego heading and a shift.
    """
    poses = np.asarray(poses, dtype=np.float64)
    x0, y0, h = ego_map_pose
    c, s = np.cos(h), np.sin(h)
    x = x0 + poses[..., 0] * c - poses[..., 1] * s
    y = y0 + poses[..., 0] * s + poses[..., 1] * c
    return np.stack([x, y, wrap_angle(poses[..., 2] + h)], axis=-1)
