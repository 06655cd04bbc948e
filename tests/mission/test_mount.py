"""The servo mount's angles: after ArduPilot's own levelling (AP_Mount_Servo::update_angle_outputs),
the optical axis lies on the plan's heading and pitch, whatever the lean the acceleration asks for."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.mission.mount import FADE_END, lean_from_acceleration, servo_targets


def _rot(axis: int, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i] = r[j, j] = c
    r[i, j], r[j, i] = -s, s
    return r


def ardupilot_axis(yaw, roll, pitch, pitch_target, pan) -> tuple[float, float]:
    """Heading and pitch (rad) of the optical axis of ArduPilot's servo pan/tilt mount (no roll servo)."""
    tilt = pitch_target - (pitch * math.cos(pan) - roll * math.sin(pan))
    axis = _rot(2, yaw) @ _rot(1, pitch) @ _rot(0, roll) @ _rot(2, pan) @ _rot(1, tilt) @ np.array([1.0, 0, 0])
    return math.atan2(axis[1], axis[0]), math.atan2(-axis[2], math.hypot(axis[0], axis[1]))


def wrapped(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=2, max_size=2), st.floats(-1.5, 1.5), st.floats(-math.pi, math.pi),
       st.floats(-55, 25), st.floats(-25, 25))
def test_the_axis_lands_on_the_plans_angles(horizontal, vertical, yaw, pitch_deg, gimbal_yaw_deg):
    acc = np.array([[*horizontal, vertical]])
    cp, gy = math.radians(pitch_deg), math.radians(gimbal_yaw_deg)
    target, pan = servo_targets(acc, np.array([yaw]), np.array([cp]), np.array([gy]))
    roll, pitch = lean_from_acceleration(acc, np.array([yaw]))
    heading, got_pitch = ardupilot_axis(yaw, roll[0], pitch[0], target[0], pan[0])
    assert abs(wrapped(heading - (yaw + gy))) < 1e-6 and abs(got_pitch - cp) < 1e-6


def test_a_level_vehicle_gets_the_plans_angles_and_a_bank_moves_the_pan():
    yaw, cp, gy = np.array([0.4, 0.0]), np.radians([-30.0, -20.0]), np.radians([5.0, 0.0])
    target, pan = servo_targets(np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]]), yaw, cp, gy)
    assert np.allclose([target[0], pan[0]], [cp[0], gy[0]])
    # accelerating east while facing north: a 14 deg bank to the right; the pan turns 5 deg
    assert math.degrees(lean_from_acceleration(np.array([[2.5, 0, 0]]), np.zeros(1))[0][0]) > 14
    assert 4.5 < math.degrees(pan[1]) < 5.5


def test_near_the_nadir_the_angles_are_left_alone():
    cp = -np.array([math.pi / 2, math.radians(80.0), FADE_END])
    target, pan = servo_targets(np.tile([2.5, 1.0, 0.0], (3, 1)), np.zeros(3), cp, np.zeros(3))
    assert np.allclose(target, cp) and np.allclose(pan, 0.0)


def test_the_drag_of_a_sideways_flight_is_a_bank_the_pan_answers():
    from wyfiwyg_cli.mission.legs import Setpoints
    from wyfiwyg_cli.mission.mount import levelled

    n = 3
    sp = Setpoints(np.arange(n) * 0.1, np.zeros((n, 3)), np.tile([5.0, 0.0, 0.0], (n, 1)), np.zeros((n, 3)),
                   np.zeros(n), np.full(n, math.radians(-20.0)), np.zeros(n))
    assert np.allclose(levelled(sp).gimbal_yaw_rad, 0.0)  # unaccelerated, without drag: level
    # facing north while flying east at 5 m/s against 0.45/s of drag: the thrust leans 13 deg right
    assert math.degrees(levelled(sp, 0.45).gimbal_yaw_rad[0]) > 4.0
