"""Camera angles for ArduPilot's servo mount, which levels the camera by subtracting Euler angles.

AP_Mount_Servo::update_angle_outputs turns an earth-frame pitch target into a tilt servo angle by
subtracting the vehicle's lean, rotated to the pan angle: tilt = pitch - (lean_pitch cos(pan) -
lean_roll sin(pan)); without a roll servo nothing undoes the roll. The camera then points along
R_body Rz(pan) Ry(tilt) x, which for a leaning vehicle is not where the plan's angles point: in the
steady bank of an orbit (14 deg at 2.5 m/s^2) a camera 20 deg down looks 3-5 deg off in heading.
`servo_targets` finds the pan and the pitch target that, after that subtraction, put the optical
axis on the plan's heading and pitch, from the lean the plan's own acceleration asks for (the
thrust vector with the plan's body heading, the drag of the vehicle's own motion included: in an
orbit that faces its centre the drag is a roll). ArduPilot still corrects for the lean it measures; only
the geometry of the roll it cannot undo comes from the plan.
"""

from __future__ import annotations

import numpy as np

G = 9.80665
SERVO_MOUNT = 1  # MNT1_TYPE
ROLL_SERVO = 8  # SERVOn_FUNCTION of a mount's roll servo
SERVO_OUTPUTS = 16
FADE_START, FADE_END = np.radians(60.0), np.radians(75.0)  # camera pitch below the horizon


def lean_from_acceleration(acceleration_enu: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ZYX Euler roll and pitch (rad) of a multirotor whose thrust gives `acceleration_enu` at body
    heading `yaw` (rad clockwise from north)."""
    a = np.atleast_2d(np.asarray(acceleration_enu, float))
    # Body z (down) is opposite the specific force, in NED: (a_n, a_e, -a_u - g).
    down = -np.column_stack([a[:, 1], a[:, 0], -a[:, 2] - G])
    down /= np.linalg.norm(down, axis=1)[:, None]
    c, s = np.cos(yaw), np.sin(yaw)
    x = c * down[:, 0] + s * down[:, 1]  # the body's down axis in the heading frame
    y = -s * down[:, 0] + c * down[:, 1]
    roll = np.arcsin(np.clip(-y, -1.0, 1.0))
    pitch = np.arctan2(x, down[:, 2])
    return roll, pitch


def servo_targets(acceleration_enu, yaw, camera_pitch, gimbal_yaw) -> tuple[np.ndarray, np.ndarray]:
    """(earth-frame pitch target, body-frame pan) to send a servo mount without a roll servo so that
    the camera looks along the plan's heading (yaw + gimbal_yaw) and `camera_pitch` (rad, + up)."""
    yaw = np.asarray(yaw, float)
    roll, pitch = lean_from_acceleration(acceleration_enu, yaw)
    heading = yaw + np.asarray(gimbal_yaw, float)
    cp = np.asarray(camera_pitch, float)
    # The optical axis in NED, then in the body frame: R_body^T = Rx(-roll) Ry(-pitch) Rz(-yaw).
    d = np.column_stack([np.cos(cp) * np.cos(heading), np.cos(cp) * np.sin(heading), -np.sin(cp)])
    cy, sy = np.cos(yaw), np.sin(yaw)
    d = np.column_stack([cy * d[:, 0] + sy * d[:, 1], -sy * d[:, 0] + cy * d[:, 1], d[:, 2]])
    cpi, spi = np.cos(pitch), np.sin(pitch)
    d = np.column_stack([cpi * d[:, 0] - spi * d[:, 2], d[:, 1], spi * d[:, 0] + cpi * d[:, 2]])
    cr, sr = np.cos(roll), np.sin(roll)
    d = np.column_stack([d[:, 0], cr * d[:, 1] + sr * d[:, 2], -sr * d[:, 1] + cr * d[:, 2]])
    pan = np.arctan2(d[:, 1], d[:, 0])
    tilt = np.arctan2(-d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    # What ArduPilot will subtract from the pitch target: the lean rotated to the pan angle.
    target = tilt + pitch * np.cos(pan) - roll * np.sin(pan)
    # Near the nadir the heading of the optical axis is the image's rotation, which a pan-tilt mount
    # can only fix by swinging the pan (by 90 deg straight down): the correction fades out there.
    weight = np.clip((FADE_END - np.abs(cp)) / (FADE_END - FADE_START), 0.0, 1.0)
    gimbal_yaw = np.asarray(gimbal_yaw, float)
    turn = (pan - gimbal_yaw + np.pi) % (2 * np.pi) - np.pi
    return cp + weight * (target - cp), gimbal_yaw + weight * turn


def px4_levels(mnt_do_stab: float | None) -> tuple[bool, bool]:
    """Whether PX4's gimbal module levels the roll and the pitch itself, subtracting the vehicle's Euler
    angles, for its MNT_DO_STAB (0 none, 1 all axes, 2 yaw only, 3 pitch only; gimbal.cpp); unknown
    values level none. Where it does not, its outputs are a gimbal's that levels itself."""
    stab = int(mnt_do_stab or 0)
    return stab == 1, stab in (1, 3)


def has_roll_servo(read_param) -> bool:
    """Whether any servo output drives the mount's roll (`read_param(name)` -> value or None)."""
    return any(read_param(f"SERVO{i}_FUNCTION") == ROLL_SERVO for i in range(1, SERVO_OUTPUTS + 1))


def levelled(sp, drag: float = 0.0):
    """`sp` (legs.Setpoints) with the gimbal angles a servo mount without a roll servo needs; the lean
    holds the vehicle's `drag` (1/s) as well as the plan's acceleration."""
    import dataclasses

    lean = sp.acceleration + drag * np.column_stack([sp.velocity[:, :2], np.zeros(len(sp.t))])
    pitch, pan = servo_targets(lean, sp.yaw, sp.gimbal_pitch_rad, sp.gimbal_yaw_rad)
    return dataclasses.replace(sp, gimbal_pitch_rad=pitch, gimbal_yaw_rad=pan)
