"""Each metric on hand-made trajectories: a wrong definition fails one of these."""

import numpy as np
import pytest

from meanfuser_policy.eval import pdm_metrics as m

T = 41  # 4 s at 10 Hz, both ends included


def straight(speed: float, accel: float = 0.0, y: float = 0.0) -> np.ndarray:
    t = np.arange(T) * m.DT
    return np.stack([speed * t + 0.5 * accel * t**2, np.full(T, y), np.zeros(T)], axis=1)


def circle(speed: float, radius: float) -> np.ndarray:
    th = speed * np.arange(T) * m.DT / radius
    return np.stack([radius * np.sin(th), radius * (1 - np.cos(th)), th], axis=1)


def no_others(n: int = 1):
    return np.zeros((T, n, 6)), np.zeros((T, n), dtype=bool)


def one_other(x0: float, speed: float, heading: float = 0.0):
    t = np.arange(T) * m.DT
    others = np.zeros((T, 1, 6))
    others[:, 0, 0] = x0 + np.cos(heading) * speed * t
    others[:, 0, 2] = heading
    others[:, 0, 3:] = (speed, 5.0, 2.0)
    return others, np.ones((T, 1), dtype=bool)


def test_smooth_constant_speed_drive_scores_one_everywhere():
    poses = straight(20.0)
    assert m.comfort(poses) == 1.0
    assert m.no_collision(np.zeros(T, bool)) == 1.0
    assert m.drivable_area_compliance(np.ones((T, 4), bool)) == 1.0
    assert m.time_to_collision(poses, np.full(T, 20.0), (5.0, 2.0), *no_others()) == 1.0
    assert m.lane_keeping(np.zeros(T)) == 1.0
    assert m.pdms(1, 1, 1, 1, 1) == 1.0 and m.epdms(1, 1, 1, 1, 1, 1, 1) == 1.0


def test_kinematics_recover_speed_and_acceleration():
    k = m.kinematics(straight(15.0, accel=1.5))
    assert k["speed"][T // 2] == pytest.approx(15.0 + 1.5 * 2.0, abs=1e-6)
    assert k["lon_acceleration"] == pytest.approx(np.full(T, 1.5), abs=1e-6)
    k = m.kinematics(circle(8.0, 20.0))
    assert k["yaw_rate"] == pytest.approx(np.full(T, 0.4), abs=1e-3)
    assert k["lat_acceleration"] == pytest.approx(np.full(T, 8.0**2 / 20.0), abs=0.05)


def from_acceleration(speed: float, accel: np.ndarray) -> np.ndarray:
    """Straight-line poses whose acceleration follows ``accel`` (one value per 0.1 s sample)."""
    v = speed + np.concatenate([[0.0], np.cumsum(accel[:-1]) * m.DT])
    x = np.concatenate([[0.0], np.cumsum((v[:-1] + v[1:]) / 2) * m.DT])
    return np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)


def test_jerk_is_the_slope_of_the_acceleration_over_the_window_as_in_navsim():
    t = np.arange(T) * m.DT
    k = m.kinematics(from_acceleration(20.0, -3.0 + 1.5 * t))  # a 4 s ramp: 1.5 m/s^3
    assert k["lon_jerk"][5:-5] == pytest.approx(np.full(T - 10, 1.5), abs=0.15)
    # Brake, release, brake (a = 2 - c (t - 2)^2): within the acceleration bounds, but with c = 1.5 the
    # fitted slope reaches about 5 m/s^3 at the window's ends and breaks the longitudinal jerk bound alone.
    for c, expected in ((1.5, 0.0), (1.0, 1.0)):
        k = m.kinematics(from_acceleration(25.0, 2.0 - c * (t - 2.0) ** 2))
        assert k["lon_acceleration"].min() > -4.05 and k["lon_acceleration"].max() < 2.40
        assert m.comfort(from_acceleration(25.0, 2.0 - c * (t - 2.0) ** 2)) == expected


def test_a_braking_onset_is_comfortable_when_the_window_fit_allows_it():
    # 0 -> -3 m/s^2 within 0.2 s: a finite-difference jerk (15 m/s^3) would fail it; NAVSIM fits the whole
    # 4 s window and sees a gentle slope.
    accel = np.where(np.arange(T) < 20, 0.0, -3.0)
    accel[20] = -1.5
    assert m.kinematics(from_acceleration(25.0, accel))["lon_jerk"].max() < 4.13
    assert m.comfort(from_acceleration(25.0, accel)) == 1.0


@pytest.mark.parametrize(
    "poses, expected",
    [
        (straight(20.0, accel=-6.0), 0.0),  # braking beyond -4.05 m/s^2
        (straight(10.0, accel=2.0), 1.0),  # within [-4.05, 2.40]
        (straight(10.0, accel=3.0), 0.0),  # accelerating beyond 2.40
        (circle(8.0, 20.0), 1.0),  # 0.4 rad/s, 3.2 m/s^2 lateral
        (circle(12.0, 10.0), 0.0),  # 1.2 rad/s yaw rate, 14.4 m/s^2 lateral
    ],
)
def test_comfort_bounds(poses, expected):
    assert m.comfort(poses) == expected


def test_leaving_the_road_gives_dac_zero_and_pdms_zero():
    corners = np.ones((T, 4), bool)
    corners[30, 1] = False  # one corner, one sample
    dac = m.drivable_area_compliance(corners)
    assert dac == 0.0 and m.pdms(1.0, dac, 1.0, 1.0, 1.0) == 0.0


def test_collision_zeroes_the_score():
    crashed = np.zeros(T, bool)
    crashed[-1] = True
    assert m.no_collision(crashed) == 0.0
    assert m.pdms(m.no_collision(crashed), 1, 1, 1, 1) == 0.0


def test_head_on_approach_gives_ttc_zero():
    poses = straight(20.0)
    others, mask = one_other(x0=60.0, speed=20.0, heading=np.pi)  # closing at 40 m/s
    assert m.time_to_collision(poses, np.full(T, 20.0), (5.0, 2.0), others, mask) == 0.0


def test_slower_car_far_ahead_and_a_car_behind_keep_ttc_one():
    poses = straight(20.0)
    assert m.time_to_collision(poses, np.full(T, 20.0), (5.0, 2.0), *one_other(x0=60.0, speed=20.0)) == 1.0
    # A faster car closing from 8 m behind (0.5 s, before it would reach the ego): its projected box
    # overlaps the ego's within 0.9 s, but it is behind: not the ego's fault, TTC stays 1.
    others, mask = one_other(x0=-8.0, speed=30.0)
    short = slice(0, 6)
    assert m.time_to_collision(poses[short], np.full(6, 20.0), (5.0, 2.0), others[short], mask[short]) == 1.0


def test_closing_in_on_a_slow_car_gives_ttc_zero():
    poses = straight(25.0)
    others, mask = one_other(x0=40.0, speed=10.0)  # gap shrinks 15 m/s from 35 m
    assert m.time_to_collision(poses, np.full(T, 25.0), (5.0, 2.0), others, mask) == 0.0


def test_ego_progress_ratio_and_small_reference():
    assert m.ego_progress(40.0, 80.0) == pytest.approx(0.5)
    assert m.ego_progress(90.0, 80.0) == 1.0
    assert m.ego_progress(0.0, 3.0) == 1.0


def test_lane_keeping_needs_two_seconds_off_centre():
    off = np.zeros(T)
    off[5:25] = 0.6  # 2.0 s
    assert m.lane_keeping(off) == 0.0
    off[:] = 0.0
    off[5:20] = 0.6  # 1.5 s
    assert m.lane_keeping(off) == 1.0


def _plan_from(poses_10hz: np.ndarray, start: int) -> np.ndarray:
    return poses_10hz[start : start + 41 : 5]  # (9, 3): start pose + 8 poses at 0.5 s


def test_consistent_plans_keep_extended_comfort_and_a_sudden_brake_breaks_it():
    cruise = straight(20.0)
    long = np.concatenate([cruise, cruise[1:] + [cruise[-1, 0], 0, 0]])
    assert m.extended_comfort(_plan_from(long, 0), _plan_from(long, 5)) == 1.0
    brake = _plan_from(long, 5).copy()
    t = np.arange(9) * 0.5
    brake[:, 0] = brake[0, 0] + 20.0 * t - 0.5 * 4.0 * t**2  # the new plan brakes at 4 m/s^2
    assert m.extended_comfort(_plan_from(long, 0), brake) == 0.0


def test_score_weights():
    assert m.pdms(1, 1, 0, 1, 1) == pytest.approx(7 / 12)
    assert m.pdms(1, 1, 1, 0.5, 0) == pytest.approx(7.5 / 12)
    assert m.epdms(1, 1, 1, 1, 0, 1, 0) == pytest.approx(12 / 16)
