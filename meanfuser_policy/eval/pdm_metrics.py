"""NAVSIM-style metrics of one 4 s window of the executed 10 Hz trajectory (DESIGN.md section 7).

All inputs are in the right-handed map frame of ``info`` (x, y in metres, heading counter-clockwise),
sampled every ``DT`` seconds; ``T`` is the number of samples (40 for a full 4 s window).

- NC  (no collision): 0 if the ego collides in the window.
- DAC (drivable area compliance): 0 if any corner of the ego box is off the road at any sample.
- TTC (time to collision): 0 if, at some sample, the ego box moved ahead at constant velocity by
  0, 0.3, 0.6 or 0.9 s overlaps another vehicle (also moved at its constant velocity) that is ahead of
  the ego. Being rear-ended does not count against the ego.
- C   (comfort): 1 if the kinematics, smoothed with NAVSIM's Savitzky-Golay windows, stay within its bounds.
- EP  (ego progress): progress / reference planner progress, clipped to [0, 1]; 1 if the reference
  progress is under 5 m.
- LK  (lane keeping): 0 if the ego stays more than 0.5 m off its lane centre for 2 s or longer.
- HC  (history comfort): comfort on the window together with the second of executed history before it
  (NAVSIM v2 checks the planned trajectory joined to the past one; closed loop, both are executed).
- EC  (extended comfort): 0 if two plans 0.5 s apart disagree, over the time they overlap, by more than
  the RMS bounds in acceleration, jerk, yaw rate or yaw acceleration.

PDMS = NC * DAC * (5 TTC + 5 EP + 2 C) / 12; EPDMS = NC * DAC * DDC * TLC * (5 EP + 5 TTC + 2 LK + 2 HC
+ 2 EC) / 16, where DDC (driving direction) and TLC (traffic lights) are 1: no scenario here has
oncoming lanes or traffic lights.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.signal import savgol_filter

from meanfuser_policy.envs.frames import box_corners, wrap_angle

DT = 0.1
"""Sample time of the executed trajectory [s]."""
TTC_HORIZONS = (0.0, 0.3, 0.6, 0.9)
"""Constant-velocity look-ahead times of the TTC check [s] (NAVSIM)."""
COMFORT_BOUNDS = {
    "lon_acceleration": (-4.05, 2.40),  # [m/s^2]
    "lat_acceleration": (-4.89, 4.89),  # [m/s^2]
    "jerk": (-8.37, 8.37),  # [m/s^3], magnitude of the jerk vector
    "lon_jerk": (-4.13, 4.13),  # [m/s^3]
    "yaw_rate": (-0.95, 0.95),  # [rad/s]
    "yaw_acceleration": (-1.93, 1.93),  # [rad/s^2]
}
"""NAVSIM's comfort bounds (PDM score)."""
EC_BOUNDS = {"acceleration": 0.7, "jerk": 0.5, "yaw_rate": 0.1, "yaw_acceleration": 0.1}
"""RMS bounds between consecutive plans for extended comfort [m/s^2, m/s^3, rad/s, rad/s^2]."""
STATE_WINDOW = 7
"""Savitzky-Golay window [samples] (0.7 s) that turns executed poses into velocities and accelerations."""
ACCELERATION_WINDOW = 8
"""NAVSIM smooths accelerations over 8 samples before it differentiates them into jerk."""
YAW_WINDOW = 5
"""NAVSIM's window for yaw rate (order 2) and yaw acceleration (order 3) [samples]."""
EP_MIN_REFERENCE_PROGRESS = 5.0
"""Below this reference progress [m] EP is 1 (NAVSIM)."""
LK_MAX_OFFSET = 0.5
"""Lane keeping: tolerated distance from the lane centre [m]."""
LK_MAX_DURATION = 2.0
"""Lane keeping: how long the ego may stay beyond that distance [s]."""


def no_collision(crashed: np.ndarray) -> float:
    """NC from per-sample crash flags ``(T,)``."""
    return 0.0 if np.any(crashed) else 1.0


def drivable_area_compliance(corners_on_road: np.ndarray) -> float:
    """DAC from per-sample corner flags ``(T, 4)``."""
    return 1.0 if np.all(corners_on_road) else 0.0


def _boxes(poses: np.ndarray, lengths: np.ndarray, widths: np.ndarray):
    return shapely.polygons([box_corners(p[:2], p[2], l, w) for p, l, w in zip(poses, lengths, widths)])


def time_to_collision(
    ego_pose: np.ndarray, ego_speed: np.ndarray, ego_size: tuple[float, float],
    others: np.ndarray, others_mask: np.ndarray, horizons: tuple[float, ...] = TTC_HORIZONS,
) -> float:
    """TTC in {0, 1}.

    Args:
        ego_pose: ``(T, 3)`` map-frame poses; ego_speed: ``(T,)`` [m/s]; ego_size: (length, width) [m].
        others: ``(T, N, 6)`` x, y, heading, speed, length, width; others_mask: ``(T, N)`` valid entries.
    """
    length, width = ego_size
    for t in range(len(ego_pose)):
        valid = np.flatnonzero(others_mask[t])
        if valid.size == 0:
            continue
        o = others[t, valid]
        ego_dir = np.array([np.cos(ego_pose[t, 2]), np.sin(ego_pose[t, 2])])
        ahead = (o[:, :2] - ego_pose[t, :2]) @ ego_dir > 0
        if not ahead.any():
            continue
        o = o[ahead]
        o_dir = np.stack([np.cos(o[:, 2]), np.sin(o[:, 2])], axis=1)
        for h in horizons:
            ego_box = shapely.polygons(box_corners(ego_pose[t, :2] + ego_dir * ego_speed[t] * h, ego_pose[t, 2], length, width))
            moved = np.concatenate([o[:, :2] + o_dir * o[:, 3:4] * h, o[:, 2:3]], axis=1)
            if shapely.intersects(ego_box, _boxes(moved, o[:, 4], o[:, 5])).any():
                return 0.0
    return 1.0


def _savgol(x: np.ndarray, window: int, order: int, deriv: int = 0, dt: float = DT) -> np.ndarray:
    """Savitzky-Golay filter with the window clipped to the signal, as NAVSIM clips it."""
    window = min(window, len(x))
    return savgol_filter(x, window, order, deriv=deriv, delta=dt)


def kinematics(poses: np.ndarray, dt: float = DT) -> dict[str, np.ndarray]:
    """The quantities of :data:`COMFORT_BOUNDS` for a trajectory ``(T, 3)``, smoothed as NAVSIM smooths them.

    NAVSIM's comfort (``pdm_comfort_metrics.py``) starts from the simulated states' accelerations; here the
    executed poses are the states, so ego-frame accelerations are first taken from them
    (:data:`STATE_WINDOW`). Then, as in NAVSIM: longitudinal and lateral acceleration are fitted over the
    whole window (order 2); the jerks are the derivative, fitted over the whole window, of the acceleration
    smoothed over :data:`ACCELERATION_WINDOW` samples (the magnitude jerk is the derivative of the
    acceleration's magnitude); yaw rate and yaw acceleration come from the unwrapped heading over
    :data:`YAW_WINDOW` samples (orders 2 and 3).
    """
    n = len(poses)
    if n <= 3:  # too short for an order-3 fit: nothing to judge
        zeros = np.zeros(n)
        return {k: zeros for k in (*COMFORT_BOUNDS, "speed")}
    heading = np.unwrap(poses[:, 2])
    vx, vy = _savgol(poses[:, 0], STATE_WINDOW, 2, 1, dt), _savgol(poses[:, 1], STATE_WINDOW, 2, 1, dt)
    ax, ay = _savgol(poses[:, 0], STATE_WINDOW, 2, 2, dt), _savgol(poses[:, 1], STATE_WINDOW, 2, 2, dt)
    c, s = np.cos(heading), np.sin(heading)
    lon_state, lat_state = ax * c + ay * s, -ax * s + ay * c

    def jerk(acceleration: np.ndarray) -> np.ndarray:
        return _savgol(_savgol(acceleration, ACCELERATION_WINDOW, 2), n, 2, 1, dt)

    return {
        "lon_acceleration": _savgol(lon_state, n, 2),
        "lat_acceleration": _savgol(lat_state, n, 2),
        "jerk": jerk(np.hypot(lon_state, lat_state)),
        "lon_jerk": jerk(lon_state),
        "yaw_rate": _savgol(heading, YAW_WINDOW, 2, 1, dt),
        "yaw_acceleration": _savgol(heading, YAW_WINDOW, 3, 2, dt),
        "speed": np.hypot(vx, vy),
    }


def comfort(poses: np.ndarray, dt: float = DT) -> float:
    """C in {0, 1}: every smoothed quantity within :data:`COMFORT_BOUNDS`."""
    k = kinematics(poses, dt)
    return float(all(np.all((lo < k[name]) & (k[name] < hi)) for name, (lo, hi) in COMFORT_BOUNDS.items()))


def ego_progress(progress: float, reference_progress: float) -> float:
    """EP in [0, 1]."""
    if reference_progress < EP_MIN_REFERENCE_PROGRESS:
        return 1.0
    return float(np.clip(progress / reference_progress, 0.0, 1.0))


def lane_keeping(lateral_offset: np.ndarray, dt: float = DT) -> float:
    """LK in {0, 1} from the distance to the lane centre ``(T,)`` [m]."""
    run = 0
    limit = int(round(LK_MAX_DURATION / dt))
    for off in np.abs(lateral_offset) > LK_MAX_OFFSET:
        run = run + 1 if off else 0
        if run >= limit:
            return 0.0
    return 1.0


def _plan_profile(poses: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """Acceleration, jerk, yaw rate and yaw acceleration of a map-frame plan ``(K, 3)`` by finite differences."""
    vel = np.diff(poses[:, :2], axis=0) / dt
    speed = np.linalg.norm(vel, axis=1)
    acc = np.diff(speed) / dt
    yaw_rate = wrap_angle(np.diff(poses[:, 2])) / dt
    return {"acceleration": acc, "jerk": np.diff(acc) / dt, "yaw_rate": yaw_rate, "yaw_acceleration": np.diff(yaw_rate) / dt}


def extended_comfort(previous_plan: np.ndarray, plan: np.ndarray, plan_dt: float = 0.5) -> float:
    """EC in {0, 1} for two consecutive map-frame plans ``(8, 3)``, each with its start pose prepended ``(9, 3)``.

    ``plan`` starts ``plan_dt`` after ``previous_plan``: sample k of ``plan`` is sample k + 1 of the previous one.
    """
    a, b = _plan_profile(previous_plan, plan_dt), _plan_profile(plan, plan_dt)
    for name, bound in EC_BOUNDS.items():
        x, y = a[name][1:], b[name][: len(a[name]) - 1]
        n = min(len(x), len(y))
        if n and np.sqrt(np.mean((x[:n] - y[:n]) ** 2)) > bound:
            return 0.0
    return 1.0


def pdms(nc: float, dac: float, ttc: float, ep: float, c: float) -> float:
    """PDM score: NC * DAC * (5 TTC + 5 EP + 2 C) / 12."""
    return nc * dac * (5 * ttc + 5 * ep + 2 * c) / 12


def epdms(nc: float, dac: float, ttc: float, ep: float, lk: float, hc: float, ec: float, ddc: float = 1.0, tlc: float = 1.0) -> float:
    """Extended PDM score: NC * DAC * DDC * TLC * (5 EP + 5 TTC + 2 LK + 2 HC + 2 EC) / 16."""
    return nc * dac * ddc * tlc * (5 * ep + 5 * ttc + 2 * lk + 2 * hc + 2 * ec) / 16
