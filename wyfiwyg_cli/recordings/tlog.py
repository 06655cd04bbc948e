"""MAVLink telemetry logs (.tlog): records of an 8-byte big-endian Unix time in microseconds followed
by one MAVLink 1 or 2 packet. Positions from GLOBAL_POSITION_INT (LOCAL_POSITION_NED without a GPS fix),
the vehicle's attitude from ATTITUDE (its heading from GLOBAL_POSITION_INT.hdg without), the camera
from GIMBAL_DEVICE_ATTITUDE_STATUS of the first gimbal or from MOUNT_STATUS. Times are the
autopilot's time_boot_ms.

GIMBAL_DEVICE_ATTITUDE_STATUS.q is, per MAVLink, roll and pitch to the horizon and yaw in the frame
its flags say (earth, or the vehicle's heading). That holds for a gimbal device sending it itself,
and for an ArduPilot autopilot (told by its HEARTBEAT) except with the servo mount: ArduPilot sends
the servo's body-frame angles under flags that say "vehicle frame" (ROLL_LOCK | PITCH_LOCK |
YAW_IN_VEHICLE_FRAME, libraries/AP_Mount/AP_Mount_Backend.cpp, send_gimbal_device_attitude_status and
get_gimbal_device_flags; AP_Mount_Servo.cpp, get_attitude_quaternion). So ArduPilot's statuses, and
its MOUNT_STATUS (pitch, roll, yaw in centidegrees, before 4.3), are read by the mount type (the table
in `angles`): from the PARAM_VALUE MNT1_TYPE when the log has it, else inferred from the data."""

from __future__ import annotations

import os
import struct

import numpy as np

from wyfiwyg_cli.base import geo, mavparam
from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import Origin
from wyfiwyg_cli.recordings.angles import (
    Attitude,
    Gimbal,
    ardupilot_mount,
    camera_angles,
    euler_quaternion,
    flag_frames,
)
from wyfiwyg_cli.recordings.textfile import library_chatter
from wyfiwyg_cli.recordings.track import Track

TYPES = [
    "GLOBAL_POSITION_INT",
    "LOCAL_POSITION_NED",
    "ATTITUDE",
    "GIMBAL_DEVICE_ATTITUDE_STATUS",
    "MOUNT_STATUS",
    "HEARTBEAT",
    "PARAM_VALUE",
]
MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_AUTOPILOT_PX4 = 3, 12
UNIX_2000, UNIX_2100 = 946684800, 4102444800
POSITION_TYPES = ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED")
# A step back of the records' wall clock longer than this is reported.
CLOCK_STEP = 1.0  # s
# time_boot_ms this far behind the newest is a reboot; a second link's copies lag far less.
REBOOT_STEP = 10.0  # s


def looks_like(head: bytes) -> bool:
    if len(head) < 10 or head[8] not in (0xFE, 0xFD):
        return False
    (usec,) = struct.unpack(">Q", head[:8])
    return UNIX_2000 < usec * 1e-6 < UNIX_2100


def read(path: str, default_pitch: float) -> Track:
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil

    notes: list[str] = []
    rows: dict[str, list] = {k: [] for k in TYPES}
    ardupilot: set[tuple[int, int]] = set()  # (system, component) of ArduPilot autopilots
    px4: set[tuple[int, int]] = set()  # and of PX4 ones, whose integer parameters come bytewise
    param_values = []
    with library_chatter(notes, "MAVLink"):
        try:
            log = mavutil.mavmmaplog(path)
        except (AttributeError, IndexError, ValueError, struct.error):
            # The indexing reader trips over a record cut short; the sequential one skips it.
            log = mavutil.mavlogfile(path)
        try:
            clock = _BootClock()
            while (msg := log.recv_match(type=TYPES, blocking=False)) is not None:
                kind = msg.get_type()
                if kind == "HEARTBEAT":
                    source = (msg.get_srcSystem(), msg.get_srcComponent())
                    if msg.autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
                        ardupilot.add(source)
                    elif msg.autopilot == MAV_AUTOPILOT_PX4:
                        px4.add(source)
                elif kind == "PARAM_VALUE":
                    param_values.append(msg)
                elif (boot := clock.time(msg)) is not None:
                    rows[kind].append((boot, msg))
        finally:
            log.close()
    params = parameters(param_values, px4)
    pos = rows["GLOBAL_POSITION_INT"]
    fixed = [(b, m) for b, m in pos if m.lat != 0 or m.lon != 0]
    if not fixed and not rows["LOCAL_POSITION_NED"]:
        fix = " with a GPS fix" if pos else ""
        raise InputError(
            f"{path}: no position messages (GLOBAL_POSITION_INT{fix} or LOCAL_POSITION_NED) in this MAVLink log"
            f"{' (is it truncated or another format?)' if not any(rows.values()) else ''}"
        )
    if fixed:
        if len(fixed) < len(pos):
            notes.append(
                f"dropped {len(pos) - len(fixed)} position samples without a GPS fix (lat = lon = 0)"
            )
        t = np.array([b for b, _ in fixed])
        ll = np.array([[m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3, m.relative_alt * 1e-3] for _, m in fixed])
        home = Origin(float(ll[0, 0]), float(ll[0, 1]), float(ll[0, 2] - ll[0, 3]))
        where = {"geodetic": ll[:, :3], "origin": home}
        wall = np.array([m._timestamp for _, m in fixed])
    else:
        local = rows["LOCAL_POSITION_NED"]
        notes.append(
            f"no GPS fix in the log{' (lat = lon = 0)' if pos else ''}: positions from "
            "LOCAL_POSITION_NED, without a geographic origin"
        )
        t = np.array([b for b, _ in local])
        where = {"enu": geo.ned_to_enu(np.array([[m.x, m.y, m.z] for _, m in local], float))}
        wall = np.array([m._timestamp for _, m in local])
    for r in clock.reboots:
        notes.append(
            f"the autopilot rebooted at {r - t[0]:.1f} s (time_boot_ms restarted): later samples are "
            "timed on from the ground station's clock"
        )
    back = np.diff(wall)
    if np.any(back < -CLOCK_STEP):
        k = int(np.argmin(back))
        notes.append(
            f"the ground station's clock stepped back {-back[k]:.0f} s at {t[k + 1] - t[0]:.1f} s: "
            "samples timed by the autopilot's clock (time_boot_ms)"
        )
    body = None
    if att := rows["ATTITUDE"]:
        roll, pitch, yaw = np.array([[m.roll, m.pitch, m.yaw] for _, m in att], float).T
        body = Attitude(np.array([b for b, _ in att]), yaw, roll, pitch)
    elif pos:
        hdg_t, hdg = np.array([b for b, _ in pos]), np.array([m.hdg for _, m in pos], float)
        known = hdg != 65535
        if known.any():
            body = Attitude(hdg_t[known], np.radians(hdg[known] * 0.01))
    frame, mount = ardupilot_mount(params)
    # The first gimbal only: 0 is a gimbal device sending for itself, 1 an autopilot's first mount.
    g = [(b, m) for b, m in rows["GIMBAL_DEVICE_ATTITUDE_STATUS"] if getattr(m, "gimbal_device_id", 0) <= 1]
    gimbal = None
    if g:
        by_ardupilot = np.array([(m.get_srcSystem(), m.get_srcComponent()) in ardupilot for _, m in g])
        frames = np.where(by_ardupilot, frame, flag_frames(np.array([m.flags for _, m in g])))
        q = np.array([m.q for _, m in g], float)
        gimbal = Gimbal(np.array([b for b, _ in g]), q, frames, mount if by_ardupilot.any() else "the gimbal")
    elif g := rows["MOUNT_STATUS"]:  # ArduPilot's own message
        cdeg = np.radians(np.array([[m.pointing_c, m.pointing_a, m.pointing_b] for _, m in g], float) * 0.01)
        gimbal = Gimbal(np.array([b for b, _ in g]), euler_quaternion(*cdeg.T), np.full(len(g), frame), mount)
    heading, pitch, source = camera_angles(t, default_pitch, body, gimbal)
    return Track(
        file=path,
        format="tlog",
        t=t,
        heading_rad=heading,
        pitch_rad=pitch,
        angle_source=source,
        vehicle_log=True,
        notes=notes,
        **where,
    )


def parameters(param_values: list, px4: set[tuple[int, int]]) -> dict[str, float]:
    """The PARAM_VALUEs' numbers by name, the last one of each: those from a PX4 autopilot (its system
    and component among `px4`) decoded bytewise. Decoded after reading, once the heartbeats have said
    which firmware sent them: a log may open with parameters."""
    return {m.param_id: mavparam.from_wire(m.param_value, m.param_type,
                                           (m.get_srcSystem(), m.get_srcComponent()) in px4)
            for m in param_values}


class _BootClock:
    """Message times on the autopilot's clock (time_boot_ms): the records' times are the ground
    station's wall clock, which can step (NTP) and stamps a second link's copies later. Messages
    without time_boot_ms (MOUNT_STATUS), or from another component (a gimbal counts its own boot
    time), are timed from the newest autopilot time plus the wall time since; None before any. A
    reboot (time_boot_ms restarting) continues the time line by the wall clock."""

    def __init__(self) -> None:
        self.source: tuple[int, int] | None = None  # (system, component) of the position messages
        self.boot: float | None = None
        self.wall = 0.0
        self.offset = 0.0  # s added to time_boot_ms after reboots
        self.reboots: list[float] = []

    def time(self, msg) -> float | None:
        ms = getattr(msg, "time_boot_ms", None)
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if self.source is None and msg.get_type() in POSITION_TYPES:
            self.source = src
        if ms is None or src != (self.source or src):
            return None if self.boot is None else self.boot + max(0.0, msg._timestamp - self.wall)
        boot = ms * 1e-3 + self.offset
        if self.boot is not None and boot < self.boot - REBOOT_STEP:
            self.offset += self.boot + max(0.0, msg._timestamp - self.wall) - boot
            boot = ms * 1e-3 + self.offset
            self.reboots.append(boot)
        if self.boot is None or boot >= self.boot:
            self.boot, self.wall = boot, msg._timestamp
        return boot
