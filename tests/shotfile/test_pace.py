"""Filled-in times respect the turn the path makes and the speeding up from rest (issue 23 item 9): an
untimed orbit stays inside the vehicle's force, with a calm camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.optimiser.planner import plan_shot
from wyfiwyg_cli.shotfile.load import load_shot
from wyfiwyg_cli.shotfile.pace import CRUISE_ACCEL_FRACTION, segment_nominal_durations, turn_curvatures
from wyfiwyg_cli.shotfile.vehicle import PROFILES


def orbit(radius: float, segments: int, vehicle: str, look_at: bool = True) -> str:
    """A full circle without times, the camera on its centre (or looking north throughout)."""
    lines = []
    for i in range(segments + 1):
        a = 2 * math.pi * i / segments
        aim = "look_at: [0, 0, 3]" if look_at else "heading: 0, pitch: -10"
        lines.append(f"  - {{position: [{radius * math.sin(a):.6f}, {-radius * math.cos(a):.6f}, 8], {aim}}}")
    return (f"version: 2\nname: statue orbit\nvehicle: {vehicle}\nlimits: {{max_altitude: 50}}\nkeyframes:\n"
            + "\n".join(lines) + "\n")


@pytest.mark.parametrize("vehicle", ["inspire3", "mavic3", "sitl-copter"])
def test_an_untimed_orbit_stays_below_the_force_limit_with_a_calm_camera(vehicle):
    """The issue's orbit: 15 m round a statue in 8 keyframes. Its times at cruise pace alone came out
    at 10.1 m/s on inspire3, the horizontal force touched at the start and the end, angular jerk
    17.1 deg/s^3 (mavic3: force touched, 10.2; sitl-copter: four keyframes missed by the jerk limit)."""
    result = plan_shot(load_shot("orbit.yaml", orbit(15.0, 8, vehicle)))
    s = result.summary
    assert s["max_force_use"] < 0.9
    assert s["mean_angular_jerk_dps3"] < 8.0
    assert not [w for w in result.warnings if "force" in w or w.startswith("keyframes[")], result.warnings


def test_a_tight_turn_sets_the_pace_where_the_camera_does_not():
    """Keyframes round a 6 m circle with the camera looking north throughout: nothing but the turn
    slows a vehicle cruising at 10 m/s, which would need 16.7 m/s^2 sideways."""
    text = orbit(6.0, 8, "{base: default, cruise_speed: 10}", look_at=False)
    shot = load_shot("turn.yaml", text)
    veh = shot.vehicle
    chord = 2 * 6.0 * math.sin(math.pi / 8)
    inner = segment_nominal_durations(shot)[1:-1]  # the segments between turns, neither end at rest
    speed = chord / inner
    assert np.all(speed**2 / 6.0 <= CRUISE_ACCEL_FRACTION * veh.max_horizontal_force / veh.mass + 1e-9)
    assert np.all(speed < 0.7 * veh.cruise_speed)
    result = plan_shot(shot)
    assert result.summary["max_force_use"] < 0.9
    assert not [w for w in result.warnings if "force" in w or w.startswith("keyframes[")], result.warnings


def test_turn_curvatures():
    a = np.linspace(0, 2 * math.pi, 9)
    circle = np.column_stack([15 * np.sin(a), -15 * np.cos(a), np.zeros(9)])
    for k in turn_curvatures(circle):
        assert k[0] == k[-1] == 0
        np.testing.assert_allclose(k[1:-1], 1 / 15)
    # straight on, climbing only, turning back (a corner of half the step, the path no circle)
    path = np.array([[0, 0, 0], [10, 0, 0], [20, 0, 0], [20, 0, 5], [20, 0, 9], [10, 0, 9], [20, 0, 9]], float)
    through, corner = turn_curvatures(path)
    np.testing.assert_allclose(through, 0, atol=1e-15)
    np.testing.assert_allclose(corner, [0, 0, 0, 0, 0, 1 / 5, 0])
    # a right angle after a 1 cm step: a sharp corner on a path of 2 m radius
    through, corner = turn_curvatures(np.array([[0, 0, 0], [0, 0.01, 0], [4, 0.01, 0]]))
    assert through[1] == pytest.approx(1 / 2, rel=1e-5) and corner[1] == pytest.approx(math.sqrt(2) / 0.01)


@settings(max_examples=60, deadline=None)
@given(radius=st.floats(3.0, 80.0), segments=st.integers(3, 12), profile=st.sampled_from(sorted(PROFILES)),
       cruise=st.floats(2.0, 20.0))
def test_filled_in_pace_keeps_the_turn_inside_its_share_of_the_force(radius, segments, profile, cruise):
    """On any circle, any profile and cruise speed: between the ends at rest the pace asks of the
    thrust (the turn's v^2 / r and the drag square to it) at most its share of the force, and no
    segment is cruised faster than the cruise speed."""
    shot = load_shot("turn.yaml", orbit(radius, segments, f"{{base: {profile}, cruise_speed: {cruise}}}",
                                        look_at=False))
    veh = shot.vehicle
    p = np.array([k.position for k in shot.keyframes])
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / segment_nominal_durations(shot)
    assert np.all(speed <= veh.cruise_speed * (1 + 1e-9))
    inner = speed[1:-1]
    curvature = turn_curvatures(p)[0]
    np.testing.assert_allclose(curvature[1:-1], 1 / radius, rtol=1e-5)  # the file rounds to the micrometre
    thrust = np.hypot(inner**2 * np.maximum(curvature[1:-2], curvature[2:-1]), veh.drag * inner)
    assert np.all(thrust <= CRUISE_ACCEL_FRACTION * veh.max_horizontal_force / veh.mass * (1 + 1e-9))
    # the ends at rest leave time to speed up and slow down on top
    assert speed[0] < inner.max() * (1 + 1e-9) and speed[-1] < inner.max() * (1 + 1e-9)


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(-5, 5)), min_size=1, max_size=12),
       holds=st.lists(st.booleans(), min_size=13, max_size=13), profile=st.sampled_from(sorted(PROFILES)))
def test_any_path_is_paced_no_faster_than_cruise_with_ramps_it_can_fly(steps, holds, profile):
    """Random paths, holds here and there: every segment takes at least its length at cruise_speed, and
    the keyframe speeds never ask to change speed faster than the planned acceleration allows."""
    from wyfiwyg_cli.shotfile.pace import _keyframe_speeds

    p = np.cumsum([[0.0, 0.0, 20.0], *steps], axis=0)
    lines = [f"  - {{position: [{x:.3f}, {y:.3f}, {z:.3f}], heading: 0{', hold: 1' if h else ''}}}"
             for (x, y, z), h in zip(p, holds, strict=False)]
    shot = load_shot("any.yaml", f"version: 1\nvehicle: {profile}\nlimits: {{min_altitude: -100}}\n"
                     "keyframes:\n" + "\n".join(lines) + "\n")
    veh = shot.vehicle
    q = np.array([k.position for k in shot.keyframes])
    length = np.linalg.norm(np.diff(q, axis=0), axis=1)
    d = segment_nominal_durations(shot)
    assert np.all(np.isfinite(d)) and np.all(d >= length / veh.cruise_speed * (1 - 1e-12))
    accel = CRUISE_ACCEL_FRACTION * veh.max_horizontal_force / veh.mass
    v = _keyframe_speeds(shot, np.full(len(q), veh.cruise_speed), length, accel)
    assert v[0] == v[-1] == 0 and np.all(v <= veh.cruise_speed * (1 + 1e-12))
    assert np.all(np.abs(np.diff(v**2)) <= 2 * accel * length * (1 + 1e-9) + 1e-12)
