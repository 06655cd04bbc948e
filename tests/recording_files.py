"""Builders of small recorded-flight files of every format import-flight reads, from one set of known
poses (the tests compare what the readers return with these poses; the benchmark builds a long log).

Each writer follows shared/reference/flight-recordings.md: tlog records are a big-endian Unix time
in microseconds and a MAVLink 2 packet; DataFlash .bin messages are A3 95 <type> and a payload
defined by FMT; ULog files are the header, flag bits, formats, subscriptions and data messages.
"""

from __future__ import annotations

import math
import os
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base import geo
from wyfiwyg_cli.base.geo import Origin

ORIGIN = Origin(47.397742, 8.545594, 488.0)  # take-off point, AMSL
T0_UNIX = 1_765_000_000.0  # the tlog's first record, s since 1970
BOOT_US = 12_000_000  # DataFlash and ULog clocks start at boot, before the flight


@dataclass
class Poses:
    """Ground truth: times, ENU positions, camera angles and the body's attitude (radians)."""

    t: np.ndarray
    position: np.ndarray
    heading_rad: np.ndarray  # camera, unwrapped
    pitch_rad: np.ndarray
    body_heading_rad: np.ndarray
    body_roll_rad: np.ndarray | None = None  # None: level
    body_pitch_rad: np.ndarray | None = None

    @property
    def gimbal_yaw_rad(self) -> np.ndarray:
        return self.heading_rad - self.body_heading_rad

    @property
    def lean(self) -> tuple[np.ndarray, np.ndarray]:
        """The body's roll and pitch."""
        zero = np.zeros(len(self.t))
        return (
            zero if self.body_roll_rad is None else self.body_roll_rad,
            zero if self.body_pitch_rad is None else self.body_pitch_rad,
        )

    def servo_angles(self) -> np.ndarray:
        """(M, 3) ZYX yaw, pitch, roll of the camera relative to the body: the angles a servo mount
        (ArduPilot's MNT1_TYPE 1) reports, which compose with the body's attitude into the camera's."""
        from scipy.spatial.transform import Rotation

        roll, pitch = self.lean
        body = Rotation.from_euler("ZYX", np.column_stack([self.body_heading_rad, pitch, roll]))
        camera = Rotation.from_euler("ZYX", np.column_stack([self.heading_rad, self.pitch_rad, np.zeros(len(self.t))]))
        return (body.inv() * camera).as_euler("ZYX")


def leaning(poses: Poses, roll_deg: float = 12.0, pitch_deg: float = 8.0) -> Poses:
    """The same flight on a vehicle that rolls and pitches (a wobble, as a multicopter's attitude
    controller gives, on a slow sway)."""
    t = poses.t
    roll = np.radians(roll_deg) * (0.6 * np.sin(0.4 * t) + 0.4 * np.sin(3.1 * t))
    pitch = np.radians(pitch_deg) * (0.6 * np.cos(0.3 * t) + 0.4 * np.sin(2.3 * t + 1.0))
    return Poses(t, poses.position, poses.heading_rad, poses.pitch_rad, poses.body_heading_rad, roll, pitch)


def orbit_flight(
    duration: float = 60.0,
    rate: float = 10.0,
    ground: float = 5.0,
    climb: float = 12.0,
    altitude: float = 30.0,
    radius: float = 40.0,
    period: float = 40.0,
    ramp: float = 2.0,
) -> Poses:
    """On the ground for `ground` s, climb to `altitude`, then orbit a point `radius` m north of the
    take-off, camera on it (so the heading goes round more than a full circle), gimbal panning."""
    t = np.arange(0.0, duration, 1.0 / rate)
    tau = np.clip((t - ground) / climb, 0.0, 1.0)
    up = altitude * (3 * tau**2 - 2 * tau**3)
    # the orbit speeds up over a few seconds, as a pilot would
    s = np.clip(t - ground - climb, 0.0, None)
    phase = 2 * np.pi / period * (s - ramp * (1.0 - np.exp(-s / ramp)))
    east, north = radius * np.sin(phase), radius - radius * np.cos(phase)
    heading = np.unwrap(np.arctan2(0.0 - east, radius - north))
    heading = np.where(t < ground + climb, heading[0], heading)
    pitch = np.where(t < ground, 0.0, -np.arctan2(up, np.hypot(east, north - radius)))
    body = heading - np.radians(15.0) * np.sin(0.3 * t)
    return Poses(t, np.column_stack([east, north, up]), heading, pitch, body)


def _geodetic(poses: Poses, origin: Origin) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return geo.enu_to_geodetic(poses.position, origin)


def _quat_wxyz(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray | None = None) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    roll = np.zeros_like(yaw) if roll is None else roll
    xyzw = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat()
    return xyzw[:, [3, 0, 1, 2]]


def _deg360(a):
    return np.degrees(a) % 360.0


# ---- text formats


def write_csv(path: Path, poses: Poses, origin: Origin | None = ORIGIN, pitch: bool = True) -> Path:
    lines = [f"# origin: {origin.lat}, {origin.lon}, {origin.alt}"] if origin else []
    lines.append("t,east,north,up,heading" + (",pitch" if pitch else ""))
    for i in range(len(poses.t)):
        e, n, u = poses.position[i]
        row = f"{poses.t[i]:.3f},{e:.4f},{n:.4f},{u:.4f},{_deg360(poses.heading_rad[i]):.4f}"
        lines.append(row + (f",{math.degrees(poses.pitch_rad[i]):.4f}" if pitch else ""))
    path.write_text("\n".join(lines) + "\n")
    return path


def earth_studio_frames(poses: Poses, origin: Origin) -> list[dict]:
    """Camera frames as Earth Studio exports them: spherical ECEF positions, XYZ Euler rotations."""
    from scipy.spatial.transform import Rotation

    lat, lon, alt = _geodetic(poses, origin)
    la, lo = np.radians(lat), np.radians(lon)
    r = 6371010.0 + alt
    ecef = np.column_stack([r * np.cos(la) * np.cos(lo), r * np.cos(la) * np.sin(lo), r * np.sin(la)])
    h, p = poses.heading_rad, poses.pitch_rad
    fwd = np.column_stack([np.sin(h) * np.cos(p), np.cos(h) * np.cos(p), np.sin(p)])
    right = np.column_stack([np.cos(h), -np.sin(h), np.zeros_like(h)])
    down = np.cross(fwd, right)
    cam_to_enu = np.stack([right, down, fwd], axis=-1)
    sl, cl, so, co = np.sin(la), np.cos(la), np.sin(lo), np.cos(lo)
    z = np.zeros_like(la)
    enu_to_ecef = np.stack(
        [
            np.stack([-so, -sl * co, cl * co], -1),
            np.stack([co, -sl * so, cl * so], -1),
            np.stack([z, cl, sl], -1),
        ],
        axis=-2,
    )
    euler = Rotation.from_matrix(enu_to_ecef @ cam_to_enu).as_euler("XYZ", degrees=True)
    return [
        {
            "position": dict(zip("xyz", map(float, ecef[i]), strict=True)),
            "rotation": dict(zip("xyz", map(float, euler[i]), strict=True)),
            "coordinate": {"latitude": float(lat[i]), "longitude": float(lon[i]), "altitude": float(alt[i])},
            "fovVertical": 40,
        }
        for i in range(len(poses.t))
    ]


def write_earth_studio(path: Path, poses: Poses, origin: Origin = ORIGIN, rate: float = 10.0) -> Path:
    import json

    frames = earth_studio_frames(poses, origin)
    doc = {
        "name": "test",
        "width": 1920,
        "height": 1080,
        "frameRate": rate,
        "numFrames": len(frames),
        "durationSeconds": len(frames) / rate,
        "cameraFrames": frames,
        "trackPoints": [],
    }
    path.write_text(json.dumps(doc))
    return path


LITCHI_HEADER = (
    "latitude,longitude,altitude(m),heading(deg),curvesize(m),rotationdir,gimbalmode,"
    "gimbalpitchangle,"
    + ",".join(f"actiontype{i},actionparam{i}" for i in range(1, 16))
    + ",altitudemode,speed(m/s),poi_latitude,poi_longitude,poi_altitude(m),poi_altitudemode,"
    "photo_timeinterval,photo_distinterval"
)


def write_litchi(
    path: Path, enu: np.ndarray, heading_deg, pitch_deg, stay_ms=None, origin: Origin = ORIGIN
) -> Path:
    """A Litchi mission: waypoints at `enu` (up = altitude above take-off), gimbal interpolated."""
    lat, lon, _ = geo.enu_to_geodetic(np.column_stack([enu[:, 0], enu[:, 1], np.zeros(len(enu))]), origin)
    rows = [LITCHI_HEADER]
    for i in range(len(enu)):
        actions = [-1, 0] * 15
        if stay_ms is not None and stay_ms[i]:
            actions[:2] = [0, int(stay_ms[i])]
        rows.append(
            ",".join(
                map(
                    str,
                    [
                        f"{lat[i]:.9f}",
                        f"{lon[i]:.9f}",
                        f"{enu[i, 2]:g}",
                        f"{heading_deg[i]:g}",
                        0,
                        0,
                        2,
                        f"{pitch_deg[i]:g}",
                        *actions,
                        0,
                        0,
                        0,
                        0,
                        0,
                        0,
                        -1,
                        -1,
                    ],
                )
            )
        )
    path.write_text("\n".join(rows) + "\n")
    return path


# ---- MAVLink telemetry log


def write_tlog(
    path: Path,
    poses: Poses,
    origin: Origin = ORIGIN,
    gimbal: str | None = "earth",
    t0: float = T0_UNIX,
    mount_type: int | None = None,
) -> Path:
    """gimbal: 'earth' or 'body' (a gimbal device's GIMBAL_DEVICE_ATTITUDE_STATUS, yaw in that
    frame), 'mount' (MOUNT_STATUS, yaw relative to the body), 'ardupilot' or 'servo' (what ArduPilot
    sends for a stabilised mount and for its servo mount: an ArduPilot HEARTBEAT, then statuses
    flagged ROLL_LOCK | PITCH_LOCK | YAW_IN_VEHICLE_FRAME, the servo's in the body frame), or None
    (no gimbal messages). mount_type: a PARAM_VALUE MNT1_TYPE first."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink.dialects.v20 import ardupilotmega

    class _Sink:
        def write(self, data):
            pass

    mav = ardupilotmega.MAVLink(_Sink(), 1, 1)
    lat, lon, alt = _geodetic(poses, origin)
    q = _quat_wxyz(poses.heading_rad if gimbal == "earth" else poses.gimbal_yaw_rad, poses.pitch_rad)
    if gimbal == "servo":
        q = _quat_wxyz(*poses.servo_angles().T)
    roll, pitch = poses.lean
    body = (poses.body_heading_rad + np.pi) % (2 * np.pi) - np.pi
    out = bytearray()
    stamp = struct.pack(">Q", int(t0 * 1e6))
    if gimbal in ("ardupilot", "servo"):
        out += stamp + mav.heartbeat_encode(2, 3, 81, 0, 3).pack(mav)  # quadrotor, ArduPilot
    if mount_type is not None:
        out += stamp + mav.param_value_encode(b"MNT1_TYPE", float(mount_type), 2, 1373, 65535).pack(mav)
    for i, t in enumerate(poses.t):
        ms = int(t * 1000)
        stamp = struct.pack(">Q", int((t0 + t) * 1e6))
        msgs = [
            mav.global_position_int_encode(
                ms,
                round(lat[i] * 1e7),
                round(lon[i] * 1e7),
                round(alt[i] * 1000),
                round(poses.position[i, 2] * 1000),
                0,
                0,
                0,
                round(_deg360(poses.body_heading_rad[i]) * 100) % 36000,
            ),
            mav.attitude_encode(ms, float(roll[i]), float(pitch[i]), float(body[i]), 0.0, 0.0, 0.0),
        ]
        if gimbal in ("earth", "body", "ardupilot", "servo"):
            flags = {"earth": 64, "body": 32}.get(gimbal, 44)
            msgs.append(
                mav.gimbal_device_attitude_status_encode(
                    0, 0, ms, flags, [float(x) for x in q[i]], 0.0, 0.0, 0.0, 0
                )
            )
        elif gimbal == "mount":
            msgs.append(
                mav.mount_status_encode(
                    0,
                    0,
                    round(math.degrees(poses.pitch_rad[i]) * 100),
                    0,
                    round(math.degrees(poses.gimbal_yaw_rad[i]) * 100),
                )
            )
        for m in msgs:
            out += stamp + m.pack(mav)
    path.write_bytes(bytes(out))
    return path


# ---- ArduPilot DataFlash, binary and text

DF_FORMATS = {  # name: (type id, format, columns), the current ArduPilot layouts
    "PARM": (132, "QNf", "TimeUS,Name,Value"),
    "POS": (129, "QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt"),
    "ATT": (130, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "MNT": (131, "QBfffffffff", "TimeUS,I,DRoll,Roll,DPitch,Pitch,DYawB,YawB,DYawE,YawE,Dist"),
}


def _dataflash_rows(poses: Poses, origin: Origin, mount: str | None, mount_type: int | None):
    """mount: 'stabilised' (MNT angles to the horizon, yaw from the nose), 'servo' (MNT angles in the
    body frame, as ArduPilot's servo mount logs them) or None (no MNT); mount_type: a PARM
    MNT1_TYPE first."""
    if mount_type is not None:
        yield "PARM", [BOOT_US, "MNT1_TYPE", float(mount_type)]
    lat, lon, alt = _geodetic(poses, origin)
    roll, pitch = (np.degrees(a) for a in poses.lean)
    servo = np.degrees(poses.servo_angles()) if mount == "servo" else None
    for i, t in enumerate(poses.t):
        us = BOOT_US + int(round(t * 1e6))
        rel = float(poses.position[i, 2])
        yield "POS", [us, lat[i], lon[i], alt[i], rel, rel]
        yaw = _deg360(poses.body_heading_rad[i])
        yield "ATT", [us, roll[i], roll[i], pitch[i], pitch[i], yaw, yaw, 0.0, 0.0, 0]
        if mount is None:
            continue
        p = math.degrees(poses.pitch_rad[i])
        gy, p_mnt, gr = servo[i] if servo is not None else (math.degrees(poses.gimbal_yaw_rad[i]), p, 0.0)
        yield "MNT", [us, 0, 0.0, gr, p, p_mnt, gy, gy, _deg360(poses.heading_rad[i]), (yaw + gy) % 360.0, 0.0]


def write_dataflash_bin(
    path: Path, poses: Poses, origin: Origin = ORIGIN, mount: str | None = "stabilised", mount_type: int | None = None
) -> Path:
    from pymavlink.DFReader import DFFormat

    out = bytearray()
    structs = {}
    for name, (tid, fmt, cols) in DF_FORMATS.items():
        f = DFFormat(tid, name, 0, fmt, cols)
        size = struct.calcsize(f.msg_struct)
        structs[name] = (tid, struct.Struct(f.msg_struct), fmt)
        out += b"\xa3\x95\x80" + struct.pack(
            "<BB4s16s64s", tid, size + 3, name.encode(), fmt.encode(), cols.encode()
        )
    scale = {"L": 1e7, "c": 100, "C": 100, "e": 100, "E": 100}
    for name, values in _dataflash_rows(poses, origin, mount, mount_type):
        tid, st, fmt = structs[name]
        raw = [
            int(round(v * scale[c])) if c in scale else v.encode() if c == "N" else v
            for c, v in zip(fmt, values, strict=True)
        ]
        out += bytes([0xA3, 0x95, tid]) + st.pack(*raw)
    path.write_bytes(bytes(out))
    return path


def write_dataflash_text(
    path: Path, poses: Poses, origin: Origin = ORIGIN, mount: str | None = "stabilised", mount_type: int | None = None
) -> Path:
    lines = ["FMT, 128, 89, FMT, BBnNZ, Type,Length,Name,Format,Columns"]
    for name, (tid, fmt, cols) in DF_FORMATS.items():
        lines.append(f"FMT, {tid}, 0, {name}, {fmt}, {cols}")
    for name, values in _dataflash_rows(poses, origin, mount, mount_type):
        lines.append(", ".join([name] + [f"{v:.9f}" if isinstance(v, float) else str(v) for v in values]))
    path.write_text("\n".join(lines) + "\n")
    return path


# ---- PX4 ULog

ULOG_TOPICS = {
    "vehicle_local_position": [
        ("uint64_t", "timestamp"),
        ("float", "x"),
        ("float", "y"),
        ("float", "z"),
        ("float", "heading"),
        ("double", "ref_lat"),
        ("double", "ref_lon"),
        ("float", "ref_alt"),
    ],
    "vehicle_attitude": [("uint64_t", "timestamp"), ("float[4]", "q")],
    "gimbal_device_attitude_status": [
        ("uint64_t", "timestamp"),
        ("uint16_t", "device_flags"),
        ("float[4]", "q"),
    ],
}
_ULOG_CODES = {"uint64_t": "Q", "float": "f", "double": "d", "uint16_t": "H", "float[4]": "4f"}


def _ulog_msg(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def px4_local_ned(enu: np.ndarray, origin: Origin) -> np.ndarray:
    """(N, 3) PX4's local x, y, z of ENU positions about `origin`: its own projection of their latitude
    and longitude (base/projection.py), z as the AMSL difference."""
    from wyfiwyg_cli.base.projection import to_north_east

    lat, lon, alt = geo.enu_to_geodetic(np.asarray(enu, float), origin)
    return np.column_stack([to_north_east(lat, lon, origin.lat, origin.lon, "px4"), origin.alt - alt])


def write_ulog(path: Path, poses: Poses, origin: Origin = ORIGIN, gimbal: str | None = "earth") -> Path:
    topics = dict(ULOG_TOPICS)
    if gimbal is None:
        del topics["gimbal_device_attitude_status"]
    out = bytearray(b"ULog\x01\x12\x35\x01" + struct.pack("<Q", BOOT_US))
    out += _ulog_msg("B", bytes(40))
    ids = {}
    for name, fields in topics.items():
        out += _ulog_msg("F", f"{name}:{''.join(f'{t} {n};' for t, n in fields)}".encode())
    for i, name in enumerate(topics):
        ids[name] = i
        out += _ulog_msg("A", struct.pack("<BH", 0, i) + name.encode())
    ned = px4_local_ned(poses.position, origin)
    roll, pitch = poses.lean
    q_body = _quat_wxyz(poses.body_heading_rad, pitch, roll)
    q_gim = _quat_wxyz(poses.heading_rad if gimbal == "earth" else poses.gimbal_yaw_rad, poses.pitch_rad)
    codes = {name: struct.Struct("<H" + "".join(_ULOG_CODES[t] for t, _ in f)) for name, f in topics.items()}
    for i, t in enumerate(poses.t):
        us = BOOT_US + int(round(t * 1e6))
        rows = {
            "vehicle_local_position": [
                us,
                *ned[i],
                float(poses.body_heading_rad[i]),
                origin.lat,
                origin.lon,
                origin.alt,
            ],
            "vehicle_attitude": [us, *q_body[i]],
            "gimbal_device_attitude_status": [us, 64 if gimbal == "earth" else 32, *q_gim[i]],
        }
        for name in topics:
            out += _ulog_msg("D", codes[name].pack(ids[name], *rows[name]))
    path.write_bytes(bytes(out))
    return path
