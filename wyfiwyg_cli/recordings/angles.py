"""Camera angles of vehicle logs: the gimbal's attitude where the log has it, turned into the earth
frame from the frame it is reported in; else the body heading and a fixed pitch; resampled onto the
position samples' times.

A gimbal attitude is a quaternion [w, x, y, z] of the camera (FRD: forward is the optical axis, down
the image's bottom) in one of three frames, per sample:

- EARTH: NED itself.
- HEADING: NED turned by the vehicle's heading only: roll and pitch to the horizon, yaw from the
  vehicle's nose (MAVLink's GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME: q_earth = q_yaw * q).
- BODY: the vehicle's body axes: q_earth = q_vehicle * q, the vehicle's roll and pitch included.
  Composed as rotations: at a 30 deg camera pitch a 10 deg vehicle roll moves the optical axis by
  about 5 deg in heading, which adding angles misses.

ArduPilot (libraries/AP_Mount of ArduCopter 4.7-dev). Every backend's get_attitude_quaternion() is
what the autopilot reports: the DataFlash MNT message logs its ZYX Euler angles as Roll, Pitch and
YawB, and YawE = YawB + the AHRS yaw, a plain sum (AP_Mount_Backend::write_log);
GIMBAL_DEVICE_ATTITUDE_STATUS carries it as q, sent from the autopilot's own component, with flags
that always say ROLL_LOCK | PITCH_LOCK | YAW_IN_VEHICLE_FRAME, i.e. HEADING
(AP_Mount_Backend::send_gimbal_device_attitude_status, get_gimbal_device_flags); before 4.3 the
same angles went out as MOUNT_STATUS. What that attitude is, by MNT1_TYPE (MNT_TYPE before 4.3):

| type | AP_Mount_*.cpp | get_attitude_quaternion() is | frame |
| --- | --- | --- | --- |
| 1 | Servo, stabilised | the servo demands: the targets less the vehicle's lean (update_angle_outputs) | BODY |
| 7 | Servo as BrushlessPWM | the targets: roll and pitch earth-frame, yaw body-frame | HEADING |
| 2, 4, 13 | SoloGimbal, SToRM32 (MAVLink), CADDX | the targets (mnt_target, get_bf_yaw), not measured | HEADING |
| 14 | XFRobot | roll_ef, pitch_ef, yaw_bf of the gimbal's latest attitude | HEADING |
| 3, 5 | Alexmos, SToRM32_serial | the gimbal's own (IMU) angles, yaw from the frame | HEADING |
| 6 | Gremsy | q of the gimbal's own GIMBAL_DEVICE_ATTITUDE_STATUS, yaw taken as from the nose | HEADING |
| 8, 10-12 | Siyi (312 order), Xacti, Viewpro, Topotek | the gimbal's angles, pitch commanded to the horizon | HEADING |
| 9 | Scripting | what the script gives set_attitude_euler(roll, pitch, yaw_bf) | HEADING |

So the flags are right except for the servo mount, the one type that reports body-frame roll and
pitch; the servo mount of ArduPilot's SITL confirms it: MNT.Pitch + ATT.Pitch is MNT.DPitch, the
commanded earth-frame pitch. A log that does not say the mount type (a ground station's tlog holds
PARAM_VALUE only when somebody asked) leaves BODY or HEADING open: `camera_angles` then takes the
reading in which the camera is steadier (see `_steadier_frame`) and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.shotfile.types import NADIR_TOLERANCE

# GIMBAL_DEVICE_FLAGS (MAVLink, and PX4's gimbal_device_attitude_status): the frame of the yaw.
FLAG_YAW_LOCK, FLAG_YAW_IN_VEHICLE_FRAME, FLAG_YAW_IN_EARTH_FRAME = 16, 32, 64
# The frame of a gimbal attitude; UNKNOWN is an ArduPilot mount of unknown type (BODY or HEADING).
EARTH, HEADING, BODY, UNKNOWN = 0, 1, 2, 3
FRAME_PHRASES = {
    EARTH: "earth frame",
    HEADING: "roll and pitch to the horizon, yaw from the vehicle's heading",
    BODY: "body-frame angles composed with the vehicle's attitude",
}
MOUNT_TYPE_PARAMS = ("MNT1_TYPE", "MNT_TYPE")  # ArduPilot's first mount: 4.3 on, and before
ARDUPILOT_SERVO = 1
ARDUPILOT_MOUNTS = {
    1: "servo",
    2: "Solo gimbal",
    3: "Alexmos",
    4: "SToRM32 MAVLink",
    5: "SToRM32 serial",
    6: "Gremsy",
    7: "brushless PWM",
    8: "Siyi",
    9: "scripting",
    10: "Xacti",
    11: "Viewpro",
    12: "Topotek",
    13: "CADDX",
    14: "XFRobot",
}
# An unknown mount is read as body-frame only when that makes the camera's earth-frame pitch vary
# less than this fraction of the other reading's: the servo's body-frame angles read as earth-frame
# carry every lean of the vehicle; on a vehicle that hardly leans both readings agree.
STEADIER = 0.5


@dataclass
class Attitude:
    """The vehicle's attitude samples (rad); roll and pitch None where the log has only a heading."""

    t: np.ndarray
    yaw: np.ndarray  # clockwise from north
    roll: np.ndarray | None = None
    pitch: np.ndarray | None = None


@dataclass
class Gimbal:
    """The gimbal's attitude samples, each in its frame (EARTH, HEADING, BODY or UNKNOWN)."""

    t: np.ndarray
    q: np.ndarray  # (M, 4) [w, x, y, z], camera FRD -> its frame
    frame: np.ndarray  # (M,)
    what: str = "the gimbal"  # named to the user


def flag_frames(flags: np.ndarray) -> np.ndarray:
    """Per sample, the frame MAVLink's GIMBAL_DEVICE_FLAGS give: EARTH with flag 64 (or yaw lock and
    neither frame flag), else HEADING; roll and pitch are to the horizon either way."""
    flags = np.asarray(flags, int)
    neither = flags & (FLAG_YAW_IN_VEHICLE_FRAME | FLAG_YAW_IN_EARTH_FRAME) == 0
    earth = (flags & FLAG_YAW_IN_EARTH_FRAME > 0) | (neither & (flags & FLAG_YAW_LOCK > 0))
    return np.where(earth, EARTH, HEADING)


def ardupilot_mount(params: dict[str, float]) -> tuple[int, str]:
    """The frame of an ArduPilot mount's reported attitude (UNKNOWN without its type among the log's
    parameters), and the mount named for the user."""
    for name in MOUNT_TYPE_PARAMS:
        if name in params:
            kind = int(params[name])
            frame = BODY if kind == ARDUPILOT_SERVO else HEADING
            return frame, f"the gimbal of an ArduPilot {ARDUPILOT_MOUNTS.get(kind, 'unknown')} mount ({name} {kind})"
    return UNKNOWN, "the gimbal of an ArduPilot mount of a type the log does not name"


def euler_quaternion(yaw, pitch, roll) -> np.ndarray:
    """(M, 4) [w, x, y, z] of ZYX Euler angles (rad), ArduPilot's Quaternion::from_euler."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat()
    return xyzw[:, [3, 0, 1, 2]]


def joint_quaternion(yaw, pitch, roll) -> np.ndarray:
    """(M, 4) [w, x, y, z] of a three-axis gimbal's joint angles (rad): the yaw motor outermost, then
    the roll motor, the camera on the pitch motor (rotations Z, X, Y in turn). PX4 stabilises such a
    gimbal by subtracting the vehicle's Euler roll and pitch from the earth-frame angles asked, which
    in this order cancels the vehicle's lean exactly (with the yaw joint at 0); read as ZYX Euler
    angles the same outputs put a SITL dolly's camera 2.0 deg rms off its asked heading (0.2 so)."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_euler("ZXY", np.column_stack([yaw, roll, pitch])).as_quat()
    return xyzw[:, [3, 0, 1, 2]]


def _known(ts: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The finite samples in time order (logs interleave links and components out of order)."""
    ts, v = np.asarray(ts, float), np.asarray(v, float)
    ok = np.isfinite(v) & np.isfinite(ts)
    order = np.argsort(ts[ok], kind="stable")
    return ts[ok][order], v[ok][order]


def interp_angle(t: np.ndarray, ts: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Angles (rad) sampled at `ts`, at times `t`, the short way between samples. Unknown (NaN)
    samples are left out: np.unwrap would carry one into every later angle."""
    ts, a = _known(ts, a)
    return interp_finite(t, ts, np.unwrap(a))


def interp_finite(t: np.ndarray, ts: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Values sampled at `ts`, at times `t`, linear between the known (finite) samples."""
    ts, v = _known(ts, v)
    if not len(ts):
        return np.full(len(t), np.nan)
    return np.interp(t, ts, v)


def body_attitude(t: np.ndarray, q: np.ndarray) -> Attitude:
    """The vehicle's attitude from (M, 4) [w, x, y, z] FRD -> NED quaternions: ZYX Euler angles, the
    yaw clockwise from north (roll and pitch do not turn it)."""
    w, x, y, z = (q[:, i] for i in range(4))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    return Attitude(t, yaw, roll, pitch)


def camera_heading(fwd_n, fwd_e, up_n, up_e, pitch) -> np.ndarray:
    """The shot format's camera heading (rad clockwise from north) from the north and east parts of
    the optical axis and the image top, and the pitch: where the camera points, and within
    NADIR_TOLERANCE of looking straight down (or up) the direction of the image's top."""
    c, s = np.cos(pitch), np.sin(pitch)
    top = np.arctan2(fwd_e * c - up_e * s, fwd_n * c - up_n * s)
    return np.where(np.abs(np.abs(pitch) - math.pi / 2) < NADIR_TOLERANCE, top, np.arctan2(fwd_e, fwd_n))


def quaternion_yaw_pitch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, 4) [w, x, y, z] FRD -> NED quaternions of a camera (gimbal) to heading (clockwise from
    north, see camera_heading: defined at nadir too) and pitch (+ up), rad; the image top is -D."""
    w, x, y, z = (q[:, i] for i in range(4))
    fwd_n, fwd_e = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
    up_n, up_e = -2 * (x * z + w * y), -2 * (y * z - w * x)
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return camera_heading(fwd_n, fwd_e, up_n, up_e, pitch), pitch


def in_earth_frame(q: np.ndarray, frame: np.ndarray, body: Attitude | None, ts: np.ndarray) -> np.ndarray:
    """(M, 4) [w, x, y, z] camera FRD -> NED: each gimbal quaternion composed with the vehicle's
    attitude at its time, as much of it as its frame (EARTH, HEADING or BODY) takes. Unknown
    (NaN or zero) quaternions stay NaN."""
    from scipy.spatial.transform import Rotation

    euler = np.zeros((len(ts), 3))  # yaw, pitch, roll of the frame the gimbal reports in
    if body is not None:
        euler[:, 0] = interp_angle(ts, body.t, body.yaw)
        if body.roll is not None:
            euler[:, 1] = interp_finite(ts, body.t, body.pitch)
            euler[:, 2] = interp_angle(ts, body.t, body.roll)
    euler[frame == HEADING, 1:] = 0.0
    euler[frame == EARTH] = 0.0
    q = np.asarray(q, float)
    ok = np.all(np.isfinite(q), axis=1) & (np.linalg.norm(q, axis=1) > 0) & np.all(np.isfinite(euler), axis=1)
    out = np.full((len(ts), 4), np.nan)
    if ok.any():
        composed = Rotation.from_euler("ZYX", euler[ok]) * Rotation.from_quat(q[ok][:, [1, 2, 3, 0]])
        out[ok] = composed.as_quat()[:, [3, 0, 1, 2]]
    return out


def _steadier_frame(body: Attitude | None, ts: np.ndarray, q: np.ndarray) -> int:
    """BODY or HEADING for an ArduPilot mount of unknown type: the reading in which the camera's
    earth-frame pitch varies less (total variation). A servo mount cancels every lean of the vehicle
    in its body-frame angles, so read as HEADING they wobble with the vehicle; a stabilised gimbal's
    angles read as BODY gain the wobble instead."""
    if body is None or body.roll is None:
        return HEADING
    order = np.argsort(ts, kind="stable")
    ts, q = ts[order], q[order]

    def variation(frame: int) -> float:
        _, pitch = quaternion_yaw_pitch(in_earth_frame(q, np.full(len(ts), frame), body, ts))
        return float(np.abs(np.diff(pitch[np.isfinite(pitch)])).sum())

    return BODY if variation(BODY) < STEADIER * variation(HEADING) else HEADING


def _gimbal_angles(t: np.ndarray, body: Attitude | None, gimbal: Gimbal) -> tuple[np.ndarray, np.ndarray, str]:
    frame = np.asarray(gimbal.frame, int).copy()
    unknown = frame == UNKNOWN
    guessed = ""
    if unknown.any():
        frame[unknown] = _steadier_frame(body, gimbal.t[unknown], gimbal.q[unknown])
        guessed = (
            ", taken as a servo mount (MNT1_TYPE 1): the camera is steadier in that reading"
            if frame[unknown][0] == BODY
            else ", taken as stabilised: read as a servo mount's (MNT1_TYPE 1) the camera is no steadier"
        )
    heading, pitch = quaternion_yaw_pitch(in_earth_frame(gimbal.q, frame, body, gimbal.t))
    frames = [f for f in (EARTH, HEADING, BODY) if np.any(frame == f)]
    phrase = f"{gimbal.what}{guessed} ({'; '.join(FRAME_PHRASES[f] for f in frames)})"
    if body is None and not np.all(frame == EARTH):
        return np.full(len(t), np.nan), interp_finite(t, gimbal.t, pitch), (
            f"{phrase}, but the vehicle's attitude the gimbal is relative to is not in the log"
        )
    if body is not None and body.roll is None and np.any(frame == BODY):
        phrase += ", but the log has no vehicle roll and pitch: composed with the heading only"
    return interp_angle(t, gimbal.t, heading), interp_finite(t, gimbal.t, pitch), phrase


def camera_angles(
    t: np.ndarray, default_pitch: float, body: Attitude | None, gimbal: Gimbal | None
) -> tuple[np.ndarray, np.ndarray, str]:
    """Heading and pitch at times `t` and a phrase saying where they came from."""
    if gimbal is not None and len(gimbal.t):
        return _gimbal_angles(t, body, gimbal)
    pitch = np.full(len(t), default_pitch)
    if body is None:
        return np.full(len(t), np.nan), pitch, "no attitude in the log"
    phrase = f"the body heading and pitch {math.degrees(default_pitch):g} deg (no gimbal attitude in the log)"
    return interp_angle(t, body.t, body.yaw), pitch, phrase
