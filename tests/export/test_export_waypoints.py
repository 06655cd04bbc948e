"""Waypoint choice: the engine model's flight, measured independently, stays within tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.export.test_export_common import arc_trajectory, build
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.export.waypoints import choose_waypoints, simulate


def _deviation(traj, plan, t):
    """Independent check on arbitrary times (between stages too): the exact ZOH solution vs the engine."""
    pose = traj.at_time(t)
    p, h, g = simulate(plan.waypoints, t)
    dm = np.linalg.norm(p - pose.position, axis=1).max()
    dh = np.abs((h - np.degrees(pose.heading_rad) + 180) % 360 - 180).max()
    dg = np.abs(g - np.degrees(pose.pitch_rad)).max()
    return dm, max(dh, dg)


def test_constant_velocity_line_needs_two_waypoints():
    t = np.linspace(0, 10, 101)
    vel = np.tile([3.0, 4.0, 0.5], (len(t), 1))
    traj = build(t, vel, np.full(len(t), math.radians(6)), np.tile([0.0, -0.05], (100, 1)), np.zeros(3))
    plan = choose_waypoints(traj)
    assert len(plan.waypoints) == 2
    assert plan.max_deviation_m < 1e-9 and plan.max_deviation_deg < 1e-9
    last = plan.waypoints[-1]
    assert np.allclose(last.position, [30.0, 40.0, 5.0])
    assert last.speed == pytest.approx(math.sqrt(9 + 16 + 0.25))
    assert last.heading_deg == pytest.approx(60.0)
    assert last.gimbal_pitch_deg == pytest.approx(math.degrees(-0.5))


def test_arc_within_tolerance_and_deviation_is_true():
    traj = arc_trajectory()
    plan = choose_waypoints(traj, 1.0, 3.0)
    assert plan.within_tolerance
    assert plan.max_deviation_m <= 1.0 and plan.max_deviation_deg <= 3.0
    assert 4 <= len(plan.waypoints) <= 15
    dm, dd = _deviation(traj, plan, traj.t)
    assert dm == pytest.approx(plan.max_deviation_m) and dd == pytest.approx(plan.max_deviation_deg)
    # between stage boundaries the engine cannot do much worse on a smooth plan
    dm_fine, dd_fine = _deviation(traj, plan, np.linspace(0, traj.duration, 5001))
    assert dm_fine <= 1.02 and dd_fine <= 3.06
    times = [w.t for w in plan.waypoints]
    assert times[0] == 0.0 and times[-1] == traj.duration and np.all(np.diff(times) > 0)


def test_the_initial_hold_becomes_a_hold():
    plan = choose_waypoints(arc_trajectory(hold=2.0))
    first = plan.waypoints[0]
    assert first.hold_s >= 2.0 - 1e-9
    # the leg after the hold starts when the hold ends: its speed is distance over the remaining time
    second = plan.waypoints[1]
    dist = np.linalg.norm(second.position - first.position)
    assert second.speed == pytest.approx(dist / (second.t - first.t - first.hold_s))


def test_tighter_tolerance_needs_more_waypoints():
    traj = arc_trajectory()
    counts = [len(choose_waypoints(traj, tol, 3 * tol).waypoints) for tol in (2.0, 1.0, 0.3, 0.1)]
    assert counts == sorted(counts) and counts[-1] > counts[0]
    tight = choose_waypoints(traj, 0.1, 0.3)
    assert tight.within_tolerance and tight.max_deviation_m <= 0.1


def test_cap_makes_tolerance_unreachable():
    plan = choose_waypoints(arc_trajectory(), 0.05, 0.2, max_waypoints=5)
    assert not plan.within_tolerance
    assert len(plan.waypoints) <= 5
    assert plan.max_deviation_m > 0.05


def test_heading_through_north_turns_the_short_way():
    t = np.linspace(0, 10, 101)
    # 340 -> 380 (= 20) degrees, unwrapped: the engine interpolates +40, never -320
    traj = build(t, np.tile([1.0, 0, 0], (101, 1)), np.full(101, math.radians(4.0)), np.zeros((100, 2)),
                 np.array([0.0, 0.0, 10.0]), heading0=math.radians(340.0))
    plan = choose_waypoints(traj)
    assert len(plan.waypoints) == 2 and plan.max_deviation_deg < 1e-9
    shifted = [w.heading_deg % 360 for w in plan.waypoints]
    assert shifted == pytest.approx([340.0, 20.0])


@pytest.mark.parametrize("kwargs", [{"engine": "spline"}, {"tolerance_m": 0}, {"max_waypoints": 1}])
def test_bad_arguments_are_input_errors(kwargs):
    with pytest.raises(InputError):
        choose_waypoints(arc_trajectory(), **kwargs)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    tol_m=st.floats(0.2, 5.0),
    tol_deg=st.floats(0.5, 10.0),
)
def test_random_smooth_trajectories_meet_tolerance(seed, tol_m, tol_deg):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 12, 121)
    # smooth random velocities: a few random sinusoids per axis
    freq = rng.uniform(0.05, 0.4, (3, 3))
    amp = rng.uniform(-4, 4, (3, 3))
    vel = np.column_stack([(amp[a] * np.sin(2 * np.pi * freq[a] * t[:, None])).sum(1) for a in range(3)])
    yaw = rng.uniform(-0.5, 0.5) * np.sin(rng.uniform(0.1, 0.5) * t)
    rates = np.column_stack([np.zeros(120), rng.uniform(-0.1, 0.1) * np.cos(0.3 * t[:-1])])
    traj = build(t, vel, yaw, rates, np.array([0.0, 0.0, 30.0]))
    plan = choose_waypoints(traj, tol_m, tol_deg)
    assert plan.within_tolerance
    dm, dd = _deviation(traj, plan, traj.t)
    assert dm <= tol_m + 1e-9 and dd <= tol_deg + 1e-9
    assert dm == pytest.approx(plan.max_deviation_m, abs=1e-9)
