"""The ArduCopter AUTO waypoint model (wyfiwyg_cli/export/ardupilot_engine.py) against ArduPilot's behaviour.

Expected values come from three independent places: the s-curve's closed form (a raised-cosine jerk
profile), the ArduCopter 4.7 source (defaults, cited by file), and ArduPilot's SCurve.cpp compiled from
that source and driven loop by loop (golden numbers below).
"""

from __future__ import annotations

import math
import re
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.mission.ardupilot_engine import ArduPilotInternalError, EngineFlight, SCurve, WpnavParams, fly

DEFAULTS = WpnavParams()
LOOP = 1.0 / DEFAULTS.loop_rate_hz  # one ArduCopter main loop (SCHED_LOOP_RATE 400 Hz)
START = (0.0, 0.0, 10.0)


@pytest.fixture(autouse=True)
def _no_internal_errors():
    """Nothing in these missions should reach one of ArduPilot's INTERNAL_ERROR paths."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ArduPilotInternalError)
        yield


def speed(f: EngineFlight) -> np.ndarray:
    return np.linalg.norm(f.velocity, axis=1)


def closed_form_time(length: float, v: float, a: float, j: float, snap: float) -> float:
    """Rest-to-rest time of a leg that reaches speed v and accel a (raised-cosine jerk of peak j, snap limit).

    Jerk ramps take tj = j*pi/(2*snap); accel rises in 2*tj + (a/j - tj), so a speed change of v takes
    T_a = tj + a/j + v/a and covers v*T_a/2 (the profile is point symmetric); T = T_a + L/v.
    """
    tj = j * math.pi / (2.0 * snap)
    return length / v + v / a + a / j + tj


def crossing_time(t: np.ndarray, x: np.ndarray, level: float) -> float:
    i = int(np.argmax(x >= level))
    return float(t[i - 1] + (level - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1]))


# --- one straight leg -------------------------------------------------------------------------------


def test_long_leg_reaches_speed_within_accel_and_jerk_and_takes_the_closed_form_time():
    length = 200.0
    f = fly(START, [((length, 0.0, 10.0), None, 0.0)], DEFAULTS)
    v = speed(f)
    assert v.max() == pytest.approx(DEFAULTS.speed_xy, abs=1e-4)
    assert np.linalg.norm(f.acceleration, axis=1).max() <= DEFAULTS.accel_xy + 1e-4
    jerk = np.linalg.norm(np.diff(f.acceleration, axis=0), axis=1) / np.diff(f.t)
    assert jerk.max() <= DEFAULTS.jerk * 1.01
    assert jerk.max() >= DEFAULTS.jerk * 0.95  # the jerk limit is actually used
    # the leg stays on the line from start to destination, and ends there
    assert np.abs(f.position[:, 1:] - [0.0, 10.0]).max() < 1e-4
    np.testing.assert_allclose(f.position[-1], (length, 0.0, 10.0), atol=1e-3)

    jerk_max, snap = DEFAULTS.scurve_jerk_snap
    total = closed_form_time(length, DEFAULTS.speed_xy, DEFAULTS.accel_xy, float(jerk_max), float(snap))
    assert total == pytest.approx(26.8, abs=1e-3)  # 20 s cruise + 4 + 2.5 + 0.3
    # by symmetry the target passes half way at half the time
    assert crossing_time(f.t, f.position[:, 0], length / 2) == pytest.approx(total / 2, abs=2 * LOOP)
    # full speed is reached at T_a = tj + a/j + v/a = 6.8 s; one jerk ramp (tj = 0.3 s) earlier the speed is
    # still short by the ramp's speed gain, Jm/2 * (tj^2/2 - 2 tj^2/pi^2) = 0.0134 m/s
    t_a = 6.8
    assert np.interp(t_a, f.t, v) == pytest.approx(DEFAULTS.speed_xy, abs=1e-4)
    assert DEFAULTS.speed_xy - np.interp(t_a - 0.3, f.t, v) == pytest.approx(0.0134, abs=1e-3)
    # ArduPilot compares position**2 with the track length**2 in float32: the leg counts as finished
    # while the target still creeps the last sub-millimetre, up to ~0.2 s before the analytic end
    assert total - 0.25 <= f.arrival[0] <= total + 2 * LOOP
    assert f.arrival[0] == pytest.approx(10676 * LOOP)  # compiled ArduPilot SCurve: loop 10676


def test_short_leg_never_reaches_full_speed():
    f = fly(START, [((8.0, 0.0, 10.0), None, 0.0)], DEFAULTS)
    assert speed(f).max() < 0.5 * DEFAULTS.speed_xy
    assert np.linalg.norm(f.acceleration, axis=1).max() < DEFAULTS.accel_xy
    np.testing.assert_allclose(f.position[-1], (8.0, 0.0, 10.0), atol=1e-3)


@pytest.mark.parametrize("climb", [30.0, -30.0])
def test_vertical_leg_uses_climb_or_descent_speed_and_vertical_accel(climb):
    f = fly(START, [((0.0, 0.0, 10.0 + climb), None, 0.0)], DEFAULTS)
    vz = f.velocity[:, 2]
    limit = DEFAULTS.speed_up if climb > 0 else DEFAULTS.speed_down
    assert np.abs(vz).max() == pytest.approx(limit, abs=1e-4)
    assert np.abs(f.acceleration[:, 2]).max() <= DEFAULTS.accel_z + 1e-4
    assert np.abs(f.acceleration[:, 2]).max() >= 0.95 * DEFAULTS.accel_z
    assert np.abs(f.position[:, :2]).max() < 1e-6
    jerk_max, snap = DEFAULTS.scurve_jerk_snap
    total = closed_form_time(abs(climb), limit, DEFAULTS.accel_z, float(jerk_max), float(snap))
    assert total - 0.25 <= f.arrival[0] <= total + 2 * LOOP


def test_steep_diagonal_leg_is_limited_by_the_climb_rate():
    # 10 m east for 20 m up: the vertical limit dominates (kinematic_limit), the leg's speed is 2.5/sin
    f = fly(START, [((10.0, 0.0, 30.0), None, 0.0)], DEFAULTS)
    assert f.velocity[:, 2].max() == pytest.approx(DEFAULTS.speed_up, abs=1e-4)
    assert f.velocity[:, 0].max() == pytest.approx(DEFAULTS.speed_up / 2, abs=1e-4)


def test_enu_axes_are_kept():
    f = fly(START, [((30.0, -40.0, 12.0), None, 0.0)], DEFAULTS)
    direction = np.array([30.0, -40.0, 2.0]) / np.linalg.norm([30.0, -40.0, 2.0])
    moving = speed(f) > 0.5
    np.testing.assert_allclose(
        f.velocity[moving] / speed(f)[moving, None], np.broadcast_to(direction, (moving.sum(), 3)), atol=1e-5
    )


# --- several legs -----------------------------------------------------------------------------------


def test_collinear_waypoints_are_passed_without_slowing():
    legs = [((100.0, 0.0, 10.0), None, 0.0), ((200.0, 0.0, 10.0), None, 0.0)]
    f = fly(START, legs, DEFAULTS)
    v = speed(f)
    near_mid = np.abs(f.position[:, 0] - 100.0) < 1.0
    assert v[near_mid].min() > 0.98 * DEFAULTS.speed_xy
    cruise = (f.position[:, 0] > 40.0) & (f.position[:, 0] < 160.0)
    assert v[cruise].min() > 0.98 * DEFAULTS.speed_xy
    assert v.max() < 1.01 * DEFAULTS.speed_xy
    # the middle waypoint counts as reached when the target passes it, not after a stop
    t_pass = crossing_time(f.t, f.position[:, 0], 100.0)
    assert f.arrival[0] == pytest.approx(t_pass, abs=0.2)
    # two legs in one go are much faster than two stops (each stop costs ~ v/a + a/j + tj)
    single = fly(START, [((100.0, 0.0, 10.0), None, 0.0)], DEFAULTS)
    assert f.arrival[1] < 2 * single.arrival[0] - 5.0


def test_right_angle_corner_is_cut_at_reduced_speed_within_the_waypoint_radius():
    corner = np.array([100.0, 0.0, 10.0])
    f = fly(START, [(tuple(corner), None, 0.0), ((100.0, 100.0, 10.0), None, 0.0)], DEFAULTS)
    v = speed(f)
    d = np.linalg.norm(f.position - corner, axis=1)
    i = int(np.argmin(d))
    assert 0.5 < d[i] <= DEFAULTS.radius * 1.05  # the corner is cut, by about WPNAV_RADIUS at most
    assert 0.1 * DEFAULTS.speed_xy < v[i] < 0.5 * DEFAULTS.speed_xy  # slower, but no stop
    assert v[d < 20.0].min() > 0.1 * DEFAULTS.speed_xy  # it keeps moving through the whole turn
    assert np.linalg.norm(f.acceleration[:, :2], axis=1).max() <= DEFAULTS.corner_accel
    np.testing.assert_allclose(f.position[-1], (100.0, 100.0, 10.0), atol=1e-3)


def test_larger_radius_cuts_the_corner_wider_and_faster():
    legs = [((100.0, 0.0, 10.0), None, 0.0), ((100.0, 100.0, 10.0), None, 0.0)]
    tight, wide = fly(START, legs, DEFAULTS), fly(START, legs, WpnavParams(radius=10.0))
    d_tight = np.linalg.norm(tight.position - [100.0, 0.0, 10.0], axis=1).min()
    d_wide = np.linalg.norm(wide.position - [100.0, 0.0, 10.0], axis=1).min()
    assert d_tight < d_wide <= 10.0 * 1.05
    assert wide.arrival[1] < tight.arrival[1]


def test_hold_stops_the_vehicle_for_the_hold_time():
    hold = 3.0
    f = fly(START, [((50.0, 0.0, 10.0), None, hold), ((100.0, 0.0, 10.0), None, 0.0)], DEFAULTS)
    assert f.hold_end[0] - f.arrival[0] == pytest.approx(hold, abs=LOOP / 2)
    holding = (f.t > f.arrival[0]) & (f.t < f.hold_end[0])
    assert holding.sum() >= int(hold / 0.02) - 2
    assert speed(f)[holding].max() < 1e-3  # float32: the target still creeps the last sub-mm
    assert np.abs(f.position[holding] - (50.0, 0.0, 10.0)).max() < 1e-3
    # it arrives there from a stop (the speed falls to ~0), unlike a hold of 0
    passing = fly(START, [((50.0, 0.0, 10.0), None, 0.0), ((100.0, 0.0, 10.0), None, 0.0)], DEFAULTS)
    assert passing.arrival[1] < f.arrival[1] - hold - 2.0
    assert f.hold_end[1] == f.arrival[1]  # last waypoint without a hold


def test_hold_on_the_last_waypoint_extends_the_flight():
    f = fly(START, [((20.0, 0.0, 10.0), None, 2.0)], DEFAULTS)
    assert f.hold_end[0] == pytest.approx(f.arrival[0] + 2.0, abs=LOOP / 2)
    assert f.t[-1] >= f.hold_end[0] - 1e-9
    assert f.t[-1] < f.hold_end[0] + 0.02


def test_change_speed_in_flight_slows_and_speeds_up_the_following_leg():
    slow = fly(START, [((100.0, 0.0, 10.0), None, 0.0), ((300.0, 0.0, 10.0), 5.0, 0.0)], DEFAULTS)
    v = speed(slow)
    cruise2 = (slow.position[:, 0] > 180.0) & (slow.position[:, 0] < 280.0)
    np.testing.assert_allclose(v[cruise2], 5.0, atol=1e-3)
    assert v[(slow.position[:, 0] > 40.0) & (slow.position[:, 0] < 90.0)].min() > 9.9
    fast = fly(START, [((100.0, 0.0, 10.0), 5.0, 0.0), ((300.0, 0.0, 10.0), 12.0, 0.0)], DEFAULTS)
    v = speed(fast)
    np.testing.assert_allclose(v[(fast.position[:, 0] > 30.0) & (fast.position[:, 0] < 90.0)], 5.0, atol=1e-3)
    assert v.max() == pytest.approx(12.0, abs=1e-3)
    # do_change_speed ignores speeds <= 0, set_speed_NE_cms those below WPNAV_WP_SPEED_MIN (10 cm/s)
    legs = [((60.0, 0.0, 10.0), None, 0.0), ((60.0, 60.0, 10.0), None, 0.0)]
    base = fly(START, legs, DEFAULTS)
    for first, second in ((0.0, 0.05), (-3.0, 0.0), (None, -3.0)):
        changed = [(legs[0][0], first, 0.0), (legs[1][0], second, 0.0)]
        np.testing.assert_array_equal(fly(START, changed, DEFAULTS).position, base.position)
    # ...but on the first leg a small speed is kept as desired_speed_override and wp_and_spline_init_cm
    # raises it to that minimum: the vehicle crawls at 0.1 m/s
    crawl = fly(START, [((1.0, 0.0, 10.0), 0.05, 0.0)], DEFAULTS)
    assert speed(crawl).max() == pytest.approx(0.1, abs=1e-4)


def test_mission_matches_compiled_ardupilot_scurve():
    """Golden values: ArduPilot 4.7's SCurve.cpp compiled (SITL flags, float32) and driven loop by loop."""
    legs = [
        ((100, 0, 10), None, 0),
        ((100, 100, 10), None, 0),
        ((0, 100, 10), 6.0, 0),
        ((0, 100, 30), None, 2.0),
        ((50, 0, 20), 12.0, 0),
    ]
    f = fly((0, 0, 10), legs, DEFAULTS)
    np.testing.assert_allclose(f.arrival / LOOP, [5847, 10817, 17986, 22162, 29734], atol=1e-6)
    np.testing.assert_allclose(f.hold_end / LOOP, [5847, 10817, 17986, 22962, 29734], atol=1e-6)
    golden = {
        2000: (16.752984619140626, 0.0, 10.0),
        6000: (99.24640625, 2.3820230102539064, 10.0),
        12000: (83.544208984375, 100.0, 10.0),
        20000: (0.0, 100.0, 21.094052734375),
    }
    for tick, pos in golden.items():
        i = int(round(tick * LOOP / 0.02))
        np.testing.assert_allclose(f.position[i], pos, atol=1e-6)

    params = WpnavParams.from_params(
        {"WPNAV_SPEED": 500, "WPNAV_ACCEL": 100, "WPNAV_JERK": 2, "WPNAV_RADIUS": 500, "ATC_INPUT_TC": 0.3}
    )
    legs = [((30, 40, 15), None, 0), ((60, 0, 15), None, 0), ((60, 0, 5), None, 0), ((80, 10, 8), 2.0, 1.0)]
    f = fly((0, 0, 10), legs, params)
    np.testing.assert_allclose(f.arrival / LOOP, [5225, 10010, 12958, 18313], atol=1e-6)
    np.testing.assert_allclose(f.hold_end / LOOP, [5225, 10010, 12958, 18713], atol=1e-6)


@st.composite
def missions(draw):
    n = draw(st.integers(1, 4))
    # on a 1 m grid: legs are either zero length or at least 1 m (sub-mm legs can hit INTERNAL_ERROR paths)
    coord = st.integers(-60, 60).map(float)
    legs = []
    for _ in range(n):
        dest = (draw(coord), draw(coord), draw(st.integers(2, 30).map(float)))
        spd = draw(st.one_of(st.none(), st.floats(1.0, 15.0)))
        hold = draw(st.sampled_from([0.0, 0.0, 1.0, 2.5]))
        legs.append((dest, spd, hold))
    params = WpnavParams(
        speed_xy=draw(st.floats(2.0, 15.0)),
        accel_xy=draw(st.floats(0.5, 5.0)),
        jerk=draw(st.floats(0.5, 5.0)),
        radius=draw(st.floats(0.5, 10.0)),
    )
    return legs, params


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions())
def test_any_mission_is_continuous_within_limits_and_ends_at_the_last_waypoint(mission):
    legs, params = mission
    f = fly(START, legs, params)
    assert np.all(np.diff(f.arrival) > 0)
    np.testing.assert_allclose(f.hold_end - f.arrival, [h for _, _, h in legs], atol=LOOP / 2)
    assert np.all(f.arrival[1:] > f.hold_end[:-1])
    np.testing.assert_allclose(f.position[-1], legs[-1][0], atol=2e-3)
    assert speed(f)[-1] < 1e-2  # float32: reached while the target still creeps its last fraction of a mm
    v_cap = max([params.speed_xy] + [s for _, s, _ in legs if s is not None])
    vh = np.linalg.norm(f.velocity[:, :2], axis=1)
    assert vh.max() <= v_cap * 1.02 + 1e-6
    assert f.velocity[:, 2].max() <= params.speed_up * 1.02 + 1e-6
    assert f.velocity[:, 2].min() >= -params.speed_down * 1.02 - 1e-6
    # the target moves continuously: no step larger than the fastest speed allows
    step = np.linalg.norm(np.diff(f.position, axis=0), axis=1)
    assert step.max() <= (np.hypot(v_cap, params.speed_up) * 1.05) * 0.02 + 1e-6
    # every waypoint is passed within WPNAV_RADIUS (stops exactly)
    for k, (dest, _, hold) in enumerate(legs):
        d = np.linalg.norm(f.position - np.asarray(dest), axis=1).min()
        assert d <= (1e-3 if hold > 0 or k == len(legs) - 1 else params.radius * 1.05 + 1e-3)


def test_sixty_second_mission_is_fast():
    legs = [
        ((60.0 * math.cos(a), 60.0 * math.sin(a), 10.0 + 3.0 * math.sin(2 * a)), None, 0.0)
        for a in np.linspace(0.3, 6.0, 8)
    ]
    t0 = time.perf_counter()
    f = fly(START, legs, DEFAULTS)
    elapsed = time.perf_counter() - t0
    assert f.t[-1] > 55.0
    assert elapsed < 1.0


def test_input_validation():
    with pytest.raises(ValueError):
        fly(START, [], DEFAULTS)
    with pytest.raises(ValueError):
        fly((0.0, 0.0), [((1.0, 0.0, 10.0), None, 0.0)], DEFAULTS)
    with pytest.raises(ValueError):
        fly(START, [((1.0, 0.0, 10.0), None, -1.0)], DEFAULTS)
    with pytest.raises(ValueError):
        fly(START, [((math.nan, 0.0, 10.0), None, 0.0)], DEFAULTS)
    with pytest.raises(ValueError):
        fly(START, [((1.0, 0.0, 10.0), None, 0.0)], DEFAULTS, dt=0.0)
    with pytest.raises(ValueError):
        WpnavParams(speed_xy=math.inf)


# --- SCurve on its own ---------------------------------------------------------------------------------


def test_scurve_zero_length_track_is_finished_at_once():
    s = SCurve()
    s.calculate_track((0, 0, 0), (0, 0, 0), 1000, 250, 150, 250, 100, 523.6, 100)
    assert s.finished()
    assert s.time_end() == 0.0


def test_scurve_speed_change_in_cruise_keeps_the_position_continuous():
    s = SCurve()
    s.calculate_track((0, 0, 0), (20000, 0, 0), 1000, 250, 150, 250, 100, 523.6, 100)
    target = [0.0] * 9
    for _ in range(4000):  # 10 s: cruising at 10 m/s
        target = [0.0] * 9
        s.advance_target_along_track(SCurve(), SCurve(), 200, 500, False, np.float32(LOOP), target)
    before = float(target[0])
    s.set_speed_max(500, 250, -150)
    _, _, v, p = s.get_jerk_accel_vel_pos_at_time(s.time)
    assert float(p) == pytest.approx(before, abs=1e-2)
    assert float(v) == pytest.approx(1000.0, abs=1e-2)
    _, _, v_later, _ = s.get_jerk_accel_vel_pos_at_time(s.time + 8.0)
    assert float(v_later) == pytest.approx(500.0, abs=1e-2)


# --- parameters -------------------------------------------------------------------------------------


def test_defaults_are_arducopter_4_7():
    # libraries/AC_WPNav/AC_WPNav.cpp: WPNAV_WP_SPEED_CMS 1000, WPNAV_WP_RADIUS_CM 200, WPNAV_WP_SPEED_UP_CMS 250,
    # WPNAV_WP_SPEED_DOWN_CMS 150, WPNAV_WP_ACCEL_Z_DEFAULT_CMSS 100, JERK 1.0, ACCEL_C 0;
    # libraries/AC_WPNav/AC_WPNav.h: WPNAV_ACCELERATION 250 (the ACCEL default) and
    # get_corner_acceleration_cmss() = 2 * accel when ACCEL_C is 0
    raw = DEFAULTS.to_params()
    assert raw["WPNAV_SPEED"] == 1000.0
    assert raw["WPNAV_RADIUS"] == 200.0
    assert raw["WPNAV_SPEED_UP"] == 250.0
    assert raw["WPNAV_SPEED_DN"] == 150.0
    assert raw["WPNAV_ACCEL"] == 250.0
    assert raw["WPNAV_ACCEL_Z"] == 100.0
    assert raw["WPNAV_JERK"] == 1.0
    assert raw["WPNAV_ACCEL_C"] == 0.0
    assert DEFAULTS.corner_accel == pytest.approx(5.0)
    assert WpnavParams(accel_xy=1.0).corner_accel == pytest.approx(2.0)
    assert WpnavParams(accel_xy=1.0, accel_corner=3.0).corner_accel == pytest.approx(3.0)
    # libraries/AC_AttitudeControl/AC_AttitudeControl.cpp: RATE_R_MAX / RATE_P_MAX 0, INPUT_TC 0.15 (Copter);
    # AC_AttitudeControl.h: AC_ATTITUDE_CONTROL_ACCEL_RP_MAX_DEFAULT_CDSS 110000
    assert raw["ATC_RATE_R_MAX"] == 0.0
    assert raw["ATC_RATE_P_MAX"] == 0.0
    assert raw["ATC_ACCEL_R_MAX"] == pytest.approx(110000.0)
    assert raw["ATC_ACCEL_P_MAX"] == pytest.approx(110000.0)
    assert raw["ATC_INPUT_TC"] == pytest.approx(0.15)
    # libraries/AP_Scheduler/AP_Scheduler.cpp: SCHEDULER_DEFAULT_LOOP_RATE 400 for Copter
    assert raw["SCHED_LOOP_RATE"] == 400.0
    # AC_WPNav::calc_scurve_jerk_and_snap: jerk = WPNAV_JERK (no rate limit), snap = jerk*pi/(2*tc)/2
    jerk, snap = DEFAULTS.scurve_jerk_snap
    assert float(jerk) == pytest.approx(1.0)
    assert float(snap) == pytest.approx(math.pi / (2 * 0.15) / 2, rel=1e-6)


def test_rate_and_accel_limits_cap_jerk_and_snap():
    jerk, snap = WpnavParams(jerk=5.0, rate_r_max=20.0, rate_p_max=30.0).scurve_jerk_snap
    assert float(jerk) == pytest.approx(math.radians(20.0) * 9.80665, rel=1e-6)
    _, snap = WpnavParams(jerk=5.0, accel_r_max=10.0, accel_p_max=20.0).scurve_jerk_snap
    assert float(snap) == pytest.approx(math.radians(10.0) * 9.80665 / 2, rel=1e-6)
    # WPNAV_JERK <= 0: ArduPilot stores the acceleration in cm/s/s as the jerk in m/s/s/s
    jerk, _ = WpnavParams(jerk=0.0).scurve_jerk_snap
    assert float(jerk) == pytest.approx(250.0)


AP_SOURCE = Path("/tmp/sitl/ardupilot")


@pytest.mark.skipif(not (AP_SOURCE / "libraries/AC_WPNav/AC_WPNav.cpp").exists(), reason="ArduPilot source not present")
def test_defaults_match_the_ardupilot_source_when_available():
    src = (AP_SOURCE / "libraries/AC_WPNav/AC_WPNav.cpp").read_text()
    header = (AP_SOURCE / "libraries/AC_WPNav/AC_WPNav.h").read_text()
    defines = dict(re.findall(r"#define\s+(\w+)\s+([-\d.]+)f?", src + header))
    found = {}
    for name, default in re.findall(r'AP_GROUPINFO\("(\w+)",\s*\d+,\s*AC_WPNav,\s*\w+,\s*([\w.]+)\)', src):
        found["WPNAV_" + name] = float(defines.get(default, default).rstrip("f"))
    raw = DEFAULTS.to_params()
    for name in (
        "WPNAV_SPEED",
        "WPNAV_RADIUS",
        "WPNAV_SPEED_UP",
        "WPNAV_SPEED_DN",
        "WPNAV_ACCEL",
        "WPNAV_ACCEL_Z",
        "WPNAV_JERK",
        "WPNAV_ACCEL_C",
    ):
        assert raw[name] == pytest.approx(found[name]), name


def test_param_names_and_missing_names_fall_back_to_defaults():
    assert set(WpnavParams.PARAM_NAMES) == set(DEFAULTS.to_params())
    assert WpnavParams.from_params({}) == DEFAULTS
    p = WpnavParams.from_params({"WPNAV_SPEED": 750, "WPNAV_ACCEL_Z": 50, "ATC_ACCEL_R_MAX": 72000, "UNRELATED": 3})
    assert p.speed_xy == 7.5
    assert p.accel_z == 0.5
    assert p.accel_r_max == 720.0
    assert p.speed_up == DEFAULTS.speed_up


@settings(max_examples=100, deadline=None)
@given(st.dictionaries(st.sampled_from(WpnavParams.PARAM_NAMES), st.floats(0.01, 1e5, allow_nan=False)))
def test_from_params_to_params_round_trip(values):
    p = WpnavParams.from_params(values)
    raw = p.to_params()
    for name, v in values.items():
        assert raw[name] == pytest.approx(v, rel=1e-12)
    q = WpnavParams.from_params(raw)
    for name in WpnavParams.PARAM_NAMES:
        assert q.to_params()[name] == pytest.approx(raw[name], rel=1e-12)
