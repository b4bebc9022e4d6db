"""Bird's-eye views around the ego: a rendered image (the camera surrogate) and a semantic label.

Both views share one ego-aligned grid (:class:`BevSpec`): the ego heading points *up* the image, the
ego's left is the image's left, and the ego sits ``back_m`` metres above the bottom edge.

- :func:`render_bev_image` uses highway-env's own graphics (``RoadGraphics``/``VehicleGraphics``) on an
  offscreen world-aligned surface, rotates it so the ego heading points up, and crops.
- :func:`rasterize_bev_semantics` draws the exact simulator state (lane polygons, lane lines, vehicle
  boxes) straight into the ego frame; it is the target of the map auxiliary head.

NOTE: rendering is offscreen with pygame surfaces only; no display is opened. Do not set
``SDL_VIDEODRIVER=dummy`` for highway-env's viewer: it renders black images (DESIGN.md section 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pygame
from highway_env.road.graphics import RoadGraphics, WorldSurface
from highway_env.road.lane import AbstractLane, LineType
from highway_env.vehicle.graphics import VehicleGraphics

from meanfuser_policy.envs.frames import box_corners, world_to_ego_points

SEMANTIC_CLASSES = ("off_road", "road", "lane_line", "vehicle", "ego")
"""Class ids of the semantic label, in order (0 = off road)."""


@dataclass(frozen=True)
class BevSpec:
    """Geometry of the ego-aligned BEV grid."""

    height_px: int = 128
    """Image rows, along the ego's forward axis [px]."""
    width_px: int = 64
    """Image columns, along the ego's lateral axis [px]."""
    pixels_per_meter: float = 1.28
    """Resolution [px/m]: the default covers 100 m x 50 m."""
    back_m: float = 25.0
    """Distance from the ego to the bottom edge [m]; the rest of the height is ahead of it."""

    def __post_init__(self) -> None:
        for name in ("height_px", "width_px"):
            if getattr(self, name) < 8:
                raise ValueError(f"BevSpec.{name}: expected >= 8 pixels, got {getattr(self, name)}")
        if self.pixels_per_meter <= 0:
            raise ValueError(f"BevSpec.pixels_per_meter: expected > 0, got {self.pixels_per_meter}")
        if not 0 <= self.back_m < self.length_m:
            raise ValueError(f"BevSpec.back_m: expected in [0, {self.length_m}), got {self.back_m}")

    @property
    def length_m(self) -> float:
        return self.height_px / self.pixels_per_meter

    @property
    def front_m(self) -> float:
        return self.length_m - self.back_m

    @property
    def half_width_m(self) -> float:
        return self.width_px / self.pixels_per_meter / 2

    def ego_to_pixels(self, points: np.ndarray) -> np.ndarray:
        """Ego-frame points ``(..., 2)`` to pixel coordinates ``(..., 2)`` as (column, row) floats."""
        col = self.width_px / 2 - points[..., 1] * self.pixels_per_meter
        row = (self.front_m - points[..., 0]) * self.pixels_per_meter
        return np.stack([col, row], axis=-1)


def _lane_sample_range(lane: AbstractLane, ego_position: np.ndarray, reach: float) -> tuple[float, float] | None:
    """Longitudinal interval of ``lane`` that may be visible within ``reach`` metres of the ego."""
    if lane.length <= 2 * reach:  # short or curved lanes: take them whole
        return 0.0, float(lane.length)
    s, _ = lane.local_coordinates(ego_position)
    lo, hi = max(0.0, s - reach), min(float(lane.length), s + reach)
    return (lo, hi) if hi > lo else None


def _visible_lanes(road, ego_position: np.ndarray, reach: float):
    for lane in road.network.lanes_list():
        if lane.distance(ego_position) <= reach + lane.length:
            span = _lane_sample_range(lane, ego_position, reach)
            if span is not None:
                yield lane, span


def rasterize_bev_semantics(road, ego, spec: BevSpec, step_m: float = 2.0) -> np.ndarray:
    """Semantic label ``(H, W)`` uint8 with the ids of :data:`SEMANTIC_CLASSES`, from the exact sim state."""
    surface = pygame.Surface((spec.width_px, spec.height_px), depth=8)
    surface.fill(0)
    reach = np.hypot(max(spec.front_m, spec.back_m), spec.half_width_m) + 10.0
    pos, heading = np.asarray(ego.position), float(ego.heading)

    def to_px(world_points: np.ndarray) -> list[tuple[float, float]]:
        return [tuple(p) for p in spec.ego_to_pixels(world_to_ego_points(world_points, pos, heading))]

    lines = []
    for lane, (s0, s1) in _visible_lanes(road, pos, reach):
        s = np.linspace(s0, s1, max(2, int(np.ceil((s1 - s0) / step_m)) + 1))
        half = np.array([lane.width_at(si) / 2 for si in s])
        left = np.array([lane.position(si, -hi) for si, hi in zip(s, half)])
        right = np.array([lane.position(si, hi) for si, hi in zip(s, half)])
        pygame.draw.polygon(surface, 1, to_px(np.concatenate([left, right[::-1]])))
        for side, edge in ((0, left), (1, right)):
            if lane.line_types[side] != LineType.NONE:
                lines.append(to_px(edge))
    for line in lines:  # after every road polygon, so no lane paints over a line
        pygame.draw.lines(surface, 2, False, line, 1)
    for vehicle in road.vehicles:
        if vehicle is ego or np.linalg.norm(vehicle.position - pos) > reach:
            continue
        corners = box_corners(vehicle.position, vehicle.heading, vehicle.LENGTH, vehicle.WIDTH)
        pygame.draw.polygon(surface, 3, to_px(corners))
    pygame.draw.polygon(surface, 4, to_px(box_corners(pos, heading, ego.LENGTH, ego.WIDTH)))
    return pygame.surfarray.array2d(surface).T.astype(np.uint8)


def render_bev_image(road, ego, spec: BevSpec, supersample: int = 2) -> np.ndarray:
    """RGB image ``(H, W, 3)`` uint8 drawn by highway-env's graphics, rotated so the ego heads up.

    Drawn at ``supersample`` times the resolution and smoothly scaled down: at the default 1.28 px/m
    highway-env's black vehicle outlines would otherwise swallow the vehicles' colours.
    """
    height, width = spec.height_px * supersample, spec.width_px * supersample
    side = int(np.ceil(np.hypot(height, width))) + 4
    surface = WorldSurface((side, side), 0, pygame.Surface((side, side)))
    surface.scaling = spec.pixels_per_meter * supersample
    surface.centering_position = [0.5, 0.5]
    pos, heading = np.asarray(ego.position), float(ego.heading)
    forward = np.array([np.cos(heading), np.sin(heading)])
    center = pos + forward * (spec.front_m - spec.back_m) / 2
    surface.move_display_window_to(center)
    RoadGraphics.display(road, surface)
    RoadGraphics.display_road_objects(road, surface, offscreen=True)
    RoadGraphics.display_traffic(road, surface, offscreen=True)
    # pygame rotates counter-clockwise on screen; the world heading is clockwise on screen.
    rotated = pygame.transform.rotate(surface, 90.0 + np.degrees(heading))
    cx, cy = rotated.get_width() / 2, rotated.get_height() / 2
    crop = pygame.Rect(int(round(cx - width / 2)), int(round(cy - height / 2)), width, height)
    small = pygame.transform.smoothscale(rotated.subsurface(crop), (spec.width_px, spec.height_px))
    pixels = pygame.surfarray.array3d(small)
    return np.ascontiguousarray(pixels.transpose(1, 0, 2))
