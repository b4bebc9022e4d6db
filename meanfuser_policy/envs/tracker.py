"""Plan tracking controller: pure pursuit for steering, feed-forward + feedback speed control.

The plan is the (8, 3) ego-frame trajectory of DESIGN.md section 3: poses at 0.5 s, 1.0 s, ... 4.0 s
after the plan time, in the ego frame *at plan time*. The tracker keeps the plan in world coordinates
and, at every 10 Hz simulation step, turns it into highway-env ``ContinuousAction`` commands
(acceleration [m/s^2], front-wheel steering angle [rad]) for highway-env's kinematic bicycle model.

Algorithm, per simulation step at time ``tau`` since the plan was given:

1. Prepend the plan-time pose (the origin) to the plan, join the poses by a cubic Hermite curve whose
   tangents follow the plan headings, and parametrise it by arc length (and the poses by time).
2. Project the ego's position on the polyline to get its arc-length progress ``s``.
3. Steering (pure pursuit): take the path point ``L = max(min_lookahead, v * lookahead_time)``
   further along, at distance ``D`` and angle ``phi`` from the ego. highway-env's bicycle (reference at
   the centre, wheelbase = length ``l``) moves along ``heading + beta`` with ``beta = atan(tan(delta) / 2)``
   and follows curvature ``2 sin(beta) / l``; the pure-pursuit arc through the target that starts along
   that direction has curvature ``2 sin(phi - beta) / D``. Equal curvatures give
   ``tan(beta) = l sin(phi) / (D + l cos(phi))`` and ``delta = atan(2 tan(beta))``. The slip depends on the
   command itself, so it is solved for, not taken from the previous step (that fed back and oscillated).
4. Speed: the plan's speed profile (segment speeds at segment midpoints) gives the reference speed
   and its slope (feed-forward acceleration); the gap between the plan's arc length at ``tau`` and
   ``s`` and the speed error add feedback.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meanfuser_policy.envs.frames import ego_to_world_points, world_to_ego_points

PLAN_HORIZON_STEPS = 8
"""Poses per plan."""
PLAN_DT = 0.5
"""Time between plan poses [s]."""
PLAN_HORIZON_S = PLAN_HORIZON_STEPS * PLAN_DT
"""Time of the last plan pose [s]: plan poses lie at 0.5, 1.0, ..., 4.0 s after the ego's origin."""


def planned_speed(plans):
    """Mean forward speed of ego-frame plans ``(..., 8, 3)`` [m/s]: the last pose's x over the horizon.

    One definition for every report that speaks of a plan's speed (GMN driving styles, plan
    consistency), measured from the ego's origin so the first 0.5 s (the part the tracker executes)
    counts. Works on numpy arrays and torch tensors alike.
    """
    return plans[..., -1, 0] / PLAN_HORIZON_S


@dataclass
class TrackerGains:
    """Controller constants. Defaults are tuned so a followed expert plan is within 0.2 m after 0.5 s."""

    lookahead_time: float = 0.2
    """Pure-pursuit lookahead distance as speed times this [s]."""
    min_lookahead: float = 3.0
    """Lower bound of the lookahead distance [m]."""
    speed_gain: float = 2.0
    """Feedback on the speed error [1/s]."""
    position_gain: float = 1.0
    """Feedback on the along-track position error [1/s^2]."""

    def __post_init__(self) -> None:
        for name in ("lookahead_time", "min_lookahead", "speed_gain", "position_gain"):
            value = getattr(self, name)
            if not value >= 0:
                raise ValueError(f"tracker.{name}: expected >= 0, got {value}")
        if self.lookahead_time == 0 and self.min_lookahead == 0:
            raise ValueError("tracker: lookahead_time and min_lookahead are both 0; pure pursuit needs a lookahead point")


def _hermite_path(poses: np.ndarray, per_segment: int) -> np.ndarray:
    """Points ``(per_segment * (N - 1) + 1, 2)`` of a cubic Hermite curve through ``poses`` ``(N, 3)``.

    The tangents follow the poses' headings (scaled by the chord), so between poses the tracked path
    bends the way the plan's headings say instead of running along 10 m chords.
    """
    p0, p1 = poses[:-1, :2], poses[1:, :2]
    chord = np.linalg.norm(p1 - p0, axis=1, keepdims=True)
    m0 = chord * np.stack([np.cos(poses[:-1, 2]), np.sin(poses[:-1, 2])], axis=1)
    m1 = chord * np.stack([np.cos(poses[1:, 2]), np.sin(poses[1:, 2])], axis=1)
    u = np.linspace(0.0, 1.0, per_segment, endpoint=False)[None, :, None]
    h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
    curve = h00 * p0[:, None] + h10 * m0[:, None] + h01 * p1[:, None] + h11 * m1[:, None]
    return np.concatenate([curve.reshape(-1, 2), poses[-1:, :2]], axis=0)


class PlanTracker:
    """Turns one plan into per-step (acceleration, steering) commands. Call :meth:`set_plan`, then :meth:`control`."""

    DENSIFY = 8
    """Path points per plan segment."""

    def __init__(self, vehicle_length: float, gains: TrackerGains | None = None) -> None:
        self.vehicle_length = vehicle_length
        self.gains = gains or TrackerGains()
        self._points: np.ndarray | None = None  # (9, 2) world-frame polyline, origin first
        self._cum_s: np.ndarray | None = None  # (9,) arc length at each point
        self._ref_speed_t: np.ndarray | None = None
        self._ref_speed_v: np.ndarray | None = None

    def set_plan(self, plan: np.ndarray, ego_position: np.ndarray, ego_heading: float, ego_speed: float) -> None:
        """Store ``plan`` (8, 3), given in the ego frame of the current pose."""
        plan = np.asarray(plan, dtype=np.float64)
        if plan.shape != (PLAN_HORIZON_STEPS, 3):
            raise ValueError(f"plan: expected shape ({PLAN_HORIZON_STEPS}, 3), got {plan.shape}")
        poses = np.concatenate([np.zeros((1, 3)), plan], axis=0)  # ego frame, origin first
        dense = _hermite_path(poses, self.DENSIFY)
        self._points = ego_to_world_points(dense, ego_position, ego_heading)
        seg = np.linalg.norm(np.diff(self._points, axis=0), axis=1)
        self._cum_s = np.concatenate([[0.0], np.cumsum(seg)])
        self._node_s = self._cum_s[:: self.DENSIFY]  # arc length at each plan pose
        node_seg = np.diff(self._node_s)
        # Segment k's mean speed holds at its midpoint; the current speed holds at tau = 0.
        mid_t = (np.arange(PLAN_HORIZON_STEPS) + 0.5) * PLAN_DT
        self._ref_speed_t = np.concatenate([[0.0], mid_t])
        self._ref_speed_v = np.concatenate([[ego_speed], node_seg / PLAN_DT])

    def reference_arc_length(self, tau: float) -> float:
        """Arc length the plan has covered ``tau`` seconds after the plan time (extrapolated at the end)."""
        times = np.arange(PLAN_HORIZON_STEPS + 1) * PLAN_DT
        if tau <= times[-1]:
            return float(np.interp(tau, times, self._node_s))
        return float(self._node_s[-1] + self._ref_speed_v[-1] * (tau - times[-1]))

    def _project(self, position: np.ndarray) -> float:
        """Arc length of the closest point of the polyline to ``position``."""
        a, b = self._points[:-1], self._points[1:]
        ab = b - a
        denom = np.maximum((ab**2).sum(axis=1), 1e-9)
        u = np.clip(((position - a) * ab).sum(axis=1) / denom, 0.0, 1.0)
        closest = a + u[:, None] * ab
        k = int(np.argmin(((closest - position) ** 2).sum(axis=1)))
        return float(self._cum_s[k] + u[k] * np.sqrt(denom[k]))

    def _point_at(self, s: float) -> np.ndarray:
        """Polyline point at arc length ``s``, extended straight beyond the last pose."""
        if s >= self._cum_s[-1]:
            direction = self._points[-1] - self._points[-2]
            norm = np.linalg.norm(direction)
            if norm < 1e-6:
                return self._points[-1].copy()
            return self._points[-1] + direction / norm * (s - self._cum_s[-1])
        return np.stack([np.interp(s, self._cum_s, self._points[:, i]) for i in range(2)])

    def control(self, tau: float, position: np.ndarray, heading: float, speed: float) -> tuple[float, float]:
        """Commands for the next simulation step.

        Args:
            tau: time since the plan was set [s].
            position, heading, speed: the ego's current world-frame state.

        Returns:
            ``(acceleration [m/s^2], steering angle [rad])``, unclipped.
        """
        g = self.gains
        s = self._project(position)
        lookahead = max(g.min_lookahead, abs(speed) * g.lookahead_time)
        if self._cum_s[-1] < 0.5:  # standing-still plan: hold the heading
            target_local = np.array([lookahead, 0.0])
        else:
            target_local = world_to_ego_points(self._point_at(s + lookahead), position, heading)
        # The centre moves along heading + slip with slip = atan(tan(delta) / 2), and the path turns at
        # curvature 2 sin(slip) / length. The arc from here through the target that starts along
        # heading + slip has curvature 2 sin(phi - slip) / D; equating both gives the slip in closed form.
        phi = np.arctan2(target_local[1], target_local[0])  # ego frame: left positive
        distance = max(float(np.hypot(*target_local)), 1e-3)
        length = self.vehicle_length
        slip = np.arctan2(length * np.sin(phi), distance + length * np.cos(phi))
        # highway-env steering is positive to the right (its world y points down).
        steer = -float(np.arctan(2.0 * np.tan(slip)))
        if speed < 0:
            steer = -steer

        v_ref = float(np.interp(tau, self._ref_speed_t, self._ref_speed_v))
        dt = 0.05
        slope = (np.interp(tau + dt, self._ref_speed_t, self._ref_speed_v) - np.interp(tau - dt, self._ref_speed_t, self._ref_speed_v)) / (2 * dt)
        s_ref = self.reference_arc_length(tau)
        accel = float(slope + g.speed_gain * (v_ref - speed) + g.position_gain * (s_ref - s))
        return accel, steer
