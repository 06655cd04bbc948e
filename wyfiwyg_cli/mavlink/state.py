"""What the vehicle tells us before anything is sent: its frame origin, home, position, parameters.

The vehicle's local NED frame starts at its EKF origin, not at the shot's origin, so positions are
placed through the origin it reports (GPS_GLOBAL_ORIGIN), or through HOME_POSITION, which carries
both the home's geodetic position and its place in the local frame, with the firmware's own
projection (base/projection.py). Nothing is assumed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wyfiwyg_cli.base import clock, mavparam
from wyfiwyg_cli.base.errors import LinkError
from wyfiwyg_cli.base.geo import Origin, enu_to_geodetic, geodetic_to_enu
from wyfiwyg_cli.base.projection import from_north_east, to_north_east
from wyfiwyg_cli.mission import mount

MSG_GPS_GLOBAL_ORIGIN = 49
MSG_HOME_POSITION = 242
CMD_REQUEST_MESSAGE = 512
CMD_SET_MESSAGE_INTERVAL = 511
# What the corridor check and progress need, and how often (ArduPilot sends nothing unasked on
# some ports).
STREAMS_HZ = {32: 10.0, 33: 5.0, 30: 10.0, 285: 10.0}  # LOCAL_POSITION_NED, GLOBAL_POSITION_INT, ATTITUDE,
# GIMBAL_DEVICE_ATTITUDE_STATUS (so that a --tlog has the camera too)

# Speed limits each firmware reports as parameters: name -> (what it limits, scale to m/s).
SPEED_PARAMS = {
    "ardupilot": {"WPNAV_SPEED": ("horizontal", 0.01), "WPNAV_SPEED_UP": ("ascent", 0.01),
                  "WPNAV_SPEED_DN": ("descent", 0.01)},
    "px4": {"MPC_XY_VEL_MAX": ("horizontal", 1.0), "MPC_Z_VEL_MAX_UP": ("ascent", 1.0),
            "MPC_Z_VEL_MAX_DN": ("descent", 1.0)},
}

# What the vehicle can do, read for preflight: name -> scale to SI (rad, m/s^2, rad; a type as is).
CAPABILITY_PARAMS = {
    "ardupilot": {"ANGLE_MAX": math.radians(0.01), "WPNAV_ACCEL": 0.01, "MNT1_TYPE": 1.0,
                  "MNT1_PITCH_MIN": math.radians(1), "MNT1_PITCH_MAX": math.radians(1),
                  "MNT1_YAW_MIN": math.radians(1), "MNT1_YAW_MAX": math.radians(1),
                  "PSC_JERK_XY": 1.0, "PSC_JERK_Z": 1.0, "RTL_CONE_SLOPE": 1.0, "SCR_ENABLE": 1.0,
                  "RTL_ALT_TYPE": 1.0, "TERRAIN_ENABLE": 1.0, "TERRAIN_SPACING": 1.0},
    # PX4 (src/modules/mc_pos_control, flight_mode_manager/tasks/Auto, gimbal), in their units: OFFBOARD's
    # setpoints reach the position controller as given, bounded by the speeds, MPC_TILTMAX_AIR and the
    # attitude controller's MC_YAWRATE_MAX (its lag is 1/MC_ROLL_P); a mission's trajectory is shaped by
    # MPC_ACC_HOR, MPC_ACC_UP_MAX, MPC_ACC_DOWN_MAX, MPC_JERK_AUTO, MPC_Z_V_AUTO_UP/DN, MPC_YAWRAUTO_MAX and
    # MPC_YAWRAUTO_ACC. (MPC_ACC_HOR_MAX, MPC_JERK_MAX and MNT_RATE_PITCH/YAW bound only the pilot's sticks.)
    # The gimbal module takes fly's GIMBAL_MANAGER_SET_ATTITUDE with MNT_MODE_IN 4 (or 0); with MNT_MODE_OUT 0
    # (AUX) it clamps the angles to MNT_MIN_PITCH..MNT_MAX_PITCH and +-MNT_RANGE_YAW/2, follows them through
    # a MNT_TAU lag, and applies an angle locked to the horizon only where MNT_DO_STAB stabilises that axis.
    "px4": {"MPC_TILTMAX_AIR": math.radians(1), "MC_YAWRATE_MAX": math.radians(1), "MPC_XY_CRUISE": 1.0,
            "MPC_ACC_HOR": 1.0, "MPC_ACC_UP_MAX": 1.0, "MPC_ACC_DOWN_MAX": 1.0, "MPC_JERK_AUTO": 1.0,
            "MPC_Z_V_AUTO_UP": 1.0, "MPC_Z_V_AUTO_DN": 1.0, "MPC_YAWRAUTO_MAX": math.radians(1),
            "MPC_YAWRAUTO_ACC": math.radians(1), "NAV_ACC_RAD": 1.0, "COM_OF_LOSS_T": 1.0, "COM_OBL_RC_ACT": 1.0,
            "MNT_MODE_IN": 1.0,
            "MNT_MODE_OUT": 1.0, "MNT_MIN_PITCH": math.radians(1), "MNT_MAX_PITCH": math.radians(1),
            "MNT_RANGE_YAW": math.radians(1), "MNT_TAU": 1.0, "MNT_DO_STAB": 1.0,
            "MC_ROLL_P": 1.0, "MC_PITCH_P": 1.0},
}

# The altitude RTL climbs to (m above home after the scale), 0 = "return at the current altitude".
RTL_ALTITUDE_PARAM = {"ardupilot": ("RTL_ALT", 0.01), "px4": ("RTL_RETURN_ALT", 1.0)}


@dataclass(frozen=True)
class VehicleFrame:
    """The vehicle's local NED frame, from a point it reports both in WGS84 and in that frame (its EKF
    origin, at zero, or its home), placed with the firmware's own projection. Positions given and
    returned are in the shot's ENU frame."""

    shot_origin: Origin
    anchor: Origin
    anchor_local_ned: np.ndarray
    firmware: str
    source: str  # "EKF origin" | "home"

    def to_local_ned(self, enu: np.ndarray) -> np.ndarray:
        lat, lon, alt = enu_to_geodetic(np.asarray(enu, float), self.shot_origin)
        ne = to_north_east(lat, lon, self.anchor.lat, self.anchor.lon, self.firmware)
        return np.concatenate([ne, (self.anchor.alt - alt)[..., None]], axis=-1) + self.anchor_local_ned

    def from_local_ned(self, ned: np.ndarray) -> np.ndarray:
        rel = np.asarray(ned, float) - self.anchor_local_ned
        lat, lon = from_north_east(rel[..., :2], self.anchor.lat, self.anchor.lon, self.firmware)
        return geodetic_to_enu(lat, lon, self.anchor.alt - rel[..., 2], self.shot_origin)


# What a vehicle must report before anything is sent, in the order it comes on an ArduCopter
# (GPS_GLOBAL_ORIGIN from ~19 s after boot, HOME_POSITION and LOCAL_POSITION_NED from ~35 s). A PX4
# SITL reports its EKF origin, home and a LOCAL_POSITION_NED within 1.4 s of starting, before it has
# a horizontal position (it streams LOCAL_POSITION_NED whether valid or not) and refuses to arm until
# its heading and position estimate pass its checks (~4.4 s): on PX4 the estimate is waited for
# before the position counts, and, to arm, its arming checks (docs/autopilots.md, PX4 readiness).
READY_PARTS = {
    "frame": "its EKF origin (GPS_GLOBAL_ORIGIN)",
    "home": "its home (HOME_POSITION)",
    "estimate": "a horizontal position estimate (ESTIMATOR_STATUS)",
    "position": "a local position (LOCAL_POSITION_NED)",
    "checks": "its arming checks passing (HEARTBEAT system_status STANDBY)",
}
BASIC_PARTS = ("frame", "home", "position")
READY_POLL_S = 1.0  # between requests for what is still missing
STREAM_REQUEST_PERIOD_S = 5.0  # ask again for the streams when positions still do not come
# ESTIMATOR_STATUS flags PX4 must set for a horizontal position: attitude, horizontal velocity, and
# the relative and absolute horizontal position (EKF2's solution_status_flags).
PX4_ESTIMATE_FLAGS = 1 | 2 | 8 | 16
PX4_STREAMS_HZ = {230: 2.0}  # ESTIMATOR_STATUS: 0.5 Hz by default on PX4's GCS link
# HEARTBEAT system_status on PX4: its checks pass disarmed / armed without / armed in a failsafe
MAV_STATE_STANDBY, MAV_STATE_ACTIVE, MAV_STATE_CRITICAL = 3, 4, 5


def ready_parts(firmware: str, arming: bool = False) -> tuple[str, ...]:
    """What the vehicle must report before anything is sent (READY_PARTS keys, in order)."""
    if firmware != "px4":
        return BASIC_PARTS
    return ("frame", "home", "estimate", "position", *(("checks",) if arming else ()))


@dataclass
class VehicleInfo:
    firmware: str
    armed: bool
    frame: VehicleFrame | None
    home: Origin | None
    position_enu: np.ndarray | None  # the vehicle now, in the shot's ENU frame
    speed_limits: dict[str, tuple[str, float]] = field(default_factory=dict)  # param -> (kind, m/s)
    rtl_altitude: tuple[str, float] | None = None  # (param, m above home)
    waited_s: float = 0.0  # how long it took to get ready (or to give up)
    capabilities: dict[str, float] = field(default_factory=dict)  # CAPABILITY_PARAMS name -> SI value
    engine_params: dict[str, float] = field(default_factory=dict)  # the mission engine's parameters, raw units
    servo_mount_without_roll: bool = False  # ArduPilot's servo mount, levelled by subtraction (mount.py)
    needed: tuple[str, ...] = BASIC_PARTS  # ready_parts: what this vehicle had to report
    unconfirmed: tuple[str, ...] = ()  # PX4's estimate and checks, when they had not passed

    @property
    def missing(self) -> tuple[str, ...]:
        """READY_PARTS keys the vehicle has not reported."""
        gone = set(_missing(self.frame, self.home, self.position_enu)) | set(self.unconfirmed)
        return tuple(k for k in self.needed if k in gone)

    def reported_words(self) -> str:
        return ", ".join(READY_PARTS[k] for k in self.needed if k not in self.missing)

    def missing_words(self) -> str:
        return ", ".join(READY_PARTS[k] for k in self.missing)


def request_message(link, msg_id: int, kind: str, timeout: float = 1.0, retries: int = 2):
    """Ask for one message with MAV_CMD_REQUEST_MESSAGE; None if the vehicle never sends it."""
    for _ in range(retries + 1):
        link.mav.command_long_send(link.target_system, link.target_component, CMD_REQUEST_MESSAGE, 0,
                                   msg_id, 0, 0, 0, 0, 0, 0)
        msg = link.recv(kind, timeout)
        if msg is not None:
            return msg
    return link.latest.get(kind)


def _bytewise(link) -> bool:
    return link.firmware == "px4"


def param_from_wire(link, msg) -> float:
    """A PARAM_VALUE's value as a number, whichever encoding the firmware uses."""
    return mavparam.from_wire(msg.param_value, msg.param_type, _bytewise(link))


def read_param(link, name: str, timeout: float = 0.5, retries: int = 2) -> float | None:
    return read_params(link, [name], timeout, retries).get(name)


PARAM_BATCH = 8  # requests in flight at once: ArduPilot queues 20 (GCS_Param), PX4 answers each at once


def read_params(link, names, timeout: float = 0.5, retries: int = 2) -> dict[str, float]:
    """Several parameters with few round trips: the requests of a batch sent together, their answers
    taken in any order, those still missing asked again. A name the vehicle does not have (PX4 says so
    with PARAM_ERROR; ArduPilot says nothing) is left out."""
    names = list(dict.fromkeys(names))
    values: dict[str, float] = {}
    absent: set[str] = set()
    for _ in range(retries + 1):
        wanted = [n for n in names if n not in values and n not in absent]
        for k in range(0, len(wanted), PARAM_BATCH):
            batch = set(wanted[k:k + PARAM_BATCH])
            for name in batch:
                link.mav.param_request_read_send(link.target_system, link.target_component, name.encode(), -1)
            deadline = clock.monotonic() + timeout
            while batch:
                msg = link.recv(("PARAM_VALUE", "PARAM_ERROR"), deadline - clock.monotonic(),
                                condition=lambda m, pending=batch: m.param_id in pending)
                if msg is None:
                    break
                batch.discard(msg.param_id)
                if msg.get_type() == "PARAM_ERROR":
                    absent.add(msg.param_id)
                    continue
                link.param_types[msg.param_id] = int(msg.param_type)
                values[msg.param_id] = param_from_wire(link, msg)
    return values


def set_param(link, name: str, value: float, timeout: float = 0.5, retries: int = 2) -> float | None:
    """PARAM_SET in the parameter's own type (read first when not yet known: PX4 refuses a REAL32 set of
    an INT32 parameter), confirmed by the PARAM_VALUE the vehicle echoes; returns the stored value or None."""
    if _bytewise(link) and name not in link.param_types and read_param(link, name, timeout, retries) is None:
        return None
    param_type = link.param_types.get(name, mavparam.REAL32)
    for _ in range(retries + 1):
        link.mav.param_set_send(link.target_system, link.target_component, name.encode(),
                                mavparam.to_wire(value, param_type, _bytewise(link)), param_type)
        msg = link.recv("PARAM_VALUE", timeout, condition=lambda m: m.param_id == name)
        if msg is not None:
            return param_from_wire(link, msg)
    return None


def _missing(frame, home, position) -> tuple[str, ...]:
    have = {"frame": frame is not None, "home": home is not None, "position": position is not None}
    return tuple(k for k in BASIC_PARTS if not have[k])


def _unconfirmed(link, needed) -> tuple[str, ...]:
    """PX4's estimate and arming checks not yet passing, from the last ESTIMATOR_STATUS and HEARTBEAT."""
    est, beat = link.latest.get("ESTIMATOR_STATUS"), link.heartbeat
    passed = {"estimate": est is not None and est.flags & PX4_ESTIMATE_FLAGS == PX4_ESTIMATE_FLAGS,
              "checks": beat is not None and beat.system_status in (MAV_STATE_STANDBY, MAV_STATE_ACTIVE)}
    return tuple(k for k in needed if k in passed and not passed[k])


def in_failsafe(link) -> bool:
    """Whether the vehicle's last heartbeat says it is armed in a failsafe."""
    return bool(link.armed and link.heartbeat.system_status == MAV_STATE_CRITICAL)


def _origin_of(msg) -> Origin:
    return Origin(msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)


def _frame_from(link, origin: Origin, ekf, home_msg) -> VehicleFrame | None:
    if ekf is not None:
        return VehicleFrame(origin, _origin_of(ekf), np.zeros(3), link.firmware, "EKF origin")
    if home_msg is not None:
        home_local = np.array([home_msg.x, home_msg.y, home_msg.z], dtype=float)
        return VehicleFrame(origin, _origin_of(home_msg), home_local, link.firmware, "home")
    return None


def current_position(link, frame: VehicleFrame | None, timeout: float = 1.0) -> np.ndarray | None:
    """The vehicle's position in the shot's ENU frame, from a fresh LOCAL_POSITION_NED."""
    if frame is None:
        return None
    msg = link.recv("LOCAL_POSITION_NED", timeout)
    if msg is None:
        return None
    return frame.from_local_ned(np.array([msg.x, msg.y, msg.z]))


def request_streams(link, timeout: float = 0.5) -> None:
    """Ask for the position and attitude messages; a refusal shows later as a missing position."""
    for msg_id, rate in {**STREAMS_HZ, **(PX4_STREAMS_HZ if link.firmware == "px4" else {})}.items():
        try:
            link.command(CMD_SET_MESSAGE_INTERVAL, (msg_id, 1e6 / rate), timeout=timeout, retries=1)
        except LinkError:
            continue


def wait_until_ready(link, origin: Origin, deadline: float, on_wait=None, needed=BASIC_PARTS):
    """Wait (until the monotonic `deadline`) for the `needed` parts (ready_parts), asking again for
    what is missing every second and telling `on_wait(missing, waited_s)` what it waits for.
    Returns (frame, home, position_enu, unconfirmed), None for what never came and the PX4 parts that
    never passed; a vehicle that reports its home but never its EKF origin is placed through its home.
    A PX4's position is taken only once its estimate holds one."""
    start = clock.monotonic()
    ekf = home_msg = None
    position = None
    last_streams = -STREAM_REQUEST_PERIOD_S
    while True:
        now = clock.monotonic()
        if now - last_streams >= STREAM_REQUEST_PERIOD_S:
            request_streams(link, 0.2)
            last_streams = now
        if ekf is None:
            ekf = request_message(link, MSG_GPS_GLOBAL_ORIGIN, "GPS_GLOBAL_ORIGIN", 0.3, retries=0)
        if home_msg is None:
            home_msg = request_message(link, MSG_HOME_POSITION, "HOME_POSITION", 0.3, retries=0)
        frame = _frame_from(link, origin, ekf, home_msg)
        unconfirmed = _unconfirmed(link, needed)
        if frame is not None and position is None and "estimate" not in unconfirmed:
            position = current_position(link, frame, 0.3)
        missing = tuple(k for k in needed if k in _missing(frame, home_msg, position) + unconfirmed)
        if not missing or clock.monotonic() >= deadline:
            home = _origin_of(home_msg) if home_msg is not None else None
            return frame, home, position, unconfirmed
        if on_wait is not None:
            on_wait(missing, clock.monotonic() - start)
        link.recv("HEARTBEAT", min(READY_POLL_S, max(0.0, deadline - clock.monotonic())))


def survey(link, origin: Origin, timeout: float = 1.0, ready_deadline: float | None = None,
           on_wait=None, arming: bool = False) -> VehicleInfo:
    """Everything preflight needs from the vehicle: first what it must report (waiting for a vehicle
    that is still getting ready until `ready_deadline`, by default `timeout` from now; with `arming`,
    a PX4's arming checks too), then its parameters, read together (read_params), each batch's answers
    waited for up to `timeout` (0.5 s at most)."""
    started = clock.monotonic()
    deadline = started + timeout if ready_deadline is None else ready_deadline
    needed = ready_parts(link.firmware, arming and not link.armed)
    frame, home, position, unconfirmed = wait_until_ready(link, origin, deadline, on_wait, needed)
    waited = clock.monotonic() - started
    speeds = SPEED_PARAMS.get(link.firmware, {})
    rtl_param = RTL_ALTITUDE_PARAM.get(link.firmware)
    scales = CAPABILITY_PARAMS.get(link.firmware, {})
    engine_names = _engine_param_names(link.firmware)
    names = [*speeds, *([rtl_param[0]] if rtl_param else []), *scales, *engine_names]
    read = read_params(link, list(dict.fromkeys(names)), timeout=min(timeout, 0.5))
    limits = {name: (kind, read[name] * scale) for name, (kind, scale) in speeds.items() if name in read}
    rtl = (rtl_param[0], read[rtl_param[0]] * rtl_param[1]) if rtl_param and rtl_param[0] in read else None
    capabilities = {name: read[name] * scale for name, scale in scales.items() if name in read}
    engine = {name: read[name] for name in engine_names if name in read}
    servo_mount = link.firmware == "ardupilot" and capabilities.get("MNT1_TYPE") == mount.SERVO_MOUNT
    without_roll = servo_mount and not mount.has_roll_servo(
        lambda name: read_param(link, name, timeout=min(timeout, 0.3), retries=1))
    return VehicleInfo(link.firmware, link.armed, frame, home, position, limits, rtl, waited, capabilities, engine,
                       without_roll, needed, unconfirmed)


def _engine_param_names(firmware: str) -> tuple[str, ...]:
    """The parameters the firmware's mission engine model reads."""
    if firmware == "ardupilot":
        from wyfiwyg_cli.mission.ardupilot_engine import WpnavParams

        return tuple(WpnavParams.PARAM_NAMES)
    if firmware == "px4":
        from wyfiwyg_cli.mission.px4_engine import Px4Params

        return Px4Params.names()
    return ()

