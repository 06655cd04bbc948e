"""PX4 levels an AUX gimbal by subtracting the vehicle's Euler roll and pitch from the angles asked
(src/modules/gimbal/output.cpp); read as a yaw-roll-pitch gimbal's joints, composed with the
vehicle's attitude, those outputs point the camera where it was asked, whatever the vehicle's lean."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wyfiwyg_cli.recordings.angles import (
    BODY,
    Attitude,
    euler_quaternion,
    in_earth_frame,
    joint_quaternion,
    quaternion_yaw_pitch,
)

DEG = st.floats(-30.0, 30.0)


def _camera(quaternion, yaw, pitch, roll, asked):
    t = np.zeros(1)
    body = Attitude(t, np.radians([yaw]), np.radians([roll]), np.radians([pitch]))
    outputs = quaternion(np.zeros(1), np.radians([asked - pitch]), np.radians([-roll]))  # PX4's subtraction
    heading, camera_pitch = quaternion_yaw_pitch(in_earth_frame(outputs, np.full(1, BODY), body, t))
    return np.degrees(heading[0]), np.degrees(camera_pitch[0])


@settings(deadline=None)  # the first example imports scipy
@given(st.floats(-180.0, 180.0), DEG, DEG, st.floats(-45.0, 10.0))
def test_px4_outputs_as_joints_point_the_camera_as_asked(yaw, pitch, roll, asked):
    heading, camera_pitch = _camera(joint_quaternion, yaw, pitch, roll, asked)
    assert abs((heading - yaw + 180.0) % 360.0 - 180.0) < 1e-6 and abs(camera_pitch - asked) < 1e-6


def test_as_zyx_euler_angles_the_lean_turns_the_camera():
    heading, _ = _camera(euler_quaternion, 0.0, 20.0, 20.0, -30.0)
    assert abs(heading) > 5.0
