"""A simulated vehicle for the tests: pymavlink on loopback UDP (or a pseudo-terminal, as a serial
telemetry radio) in a thread, on the program's clock (wyfiwyg_cli.base.clock: the tests' `fast_clock`
runs it and this vehicle faster than real time).

It sends heartbeats and positions, answers HOME_POSITION / GPS_GLOBAL_ORIGIN requests, params and
commands, speaks the mission protocol (upload and download, MISSION and FENCE) with injectable
faults, follows streamed setpoints perfectly, and records everything the GCS sent.
"""

from __future__ import annotations

import math
import os
import select
import socket
import struct
import threading
from dataclasses import dataclass, field

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.mavlink.link import mavutil

ARDUPILOT, PX4 = 3, 12
# The firmwares' default speed limits, so preflight finds what a real vehicle reports.
DEFAULT_PARAMS = {ARDUPILOT: {"WPNAV_SPEED": 1000.0, "WPNAV_SPEED_UP": 250.0, "WPNAV_SPEED_DN": 150.0,
                              "RTL_ALT": 1500.0, "WP_YAW_BEHAVIOR": 2.0, "ANGLE_MAX": 3000.0,
                              "WPNAV_ACCEL": 250.0, "MNT1_TYPE": 1.0, "MNT1_PITCH_MIN": -90.0,
                              "MNT1_PITCH_MAX": 30.0, "MNT1_YAW_MIN": -30.0, "MNT1_YAW_MAX": 30.0,
                              "WPNAV_ACCEL_Z": 100.0, "WPNAV_JERK": 1.0, "WPNAV_ACCEL_C": 0.0, "WPNAV_RADIUS": 200.0,
                              "ATC_RATE_R_MAX": 0.0, "ATC_RATE_P_MAX": 0.0, "ATC_ACCEL_R_MAX": 110000.0,
                              "ATC_ACCEL_P_MAX": 110000.0, "ATC_INPUT_TC": 0.15, "SCHED_LOOP_RATE": 400.0,
                              "PSC_JERK_XY": 5.0, "PSC_JERK_Z": 5.0, "PSC_VELXY_FF": 0.0,
                              "RTL_ALT_TYPE": 0.0, "TERRAIN_ENABLE": 1.0, "TERRAIN_SPACING": 100.0,
                              # four motors, then the servo mount's tilt and pan (as tests/sitl/gimbal.parm)
                              **{f"SERVO{i}_FUNCTION": float({1: 33, 2: 34, 3: 35, 4: 36, 9: 7, 10: 6}.get(i, 0))
                                 for i in range(1, 17)}},
                  # as PX4 SITL (SIH quadx, airframe 10040) reports them, started with MNT_MODE_IN 4 and
                  # MNT_MODE_OUT 0 as tests/sitl and /tmp/px4/with-px4.sh run it (its own default is -1)
                  PX4: {"MPC_XY_VEL_MAX": 12.0, "MPC_Z_VEL_MAX_UP": 3.0, "MPC_Z_VEL_MAX_DN": 1.5,
                        "RTL_RETURN_ALT": 30.0, "COM_OBL_RC_ACT": 0, "NAV_RCL_ACT": 2, "NAV_DLL_ACT": 0,
                        "COM_RC_IN_MODE": 1, "MPC_TILTMAX_AIR": 45.0, "MC_YAWRATE_MAX": 200.0,
                        "MPC_XY_CRUISE": 5.0, "MPC_ACC_HOR": 3.0, "MPC_ACC_HOR_MAX": 5.0, "MPC_ACC_UP_MAX": 4.0,
                        "MPC_ACC_DOWN_MAX": 3.0, "MPC_JERK_AUTO": 4.0, "MPC_JERK_MAX": 8.0,
                        "MPC_Z_V_AUTO_UP": 3.0, "MPC_Z_V_AUTO_DN": 1.5, "MPC_YAWRAUTO_MAX": 60.0,
                        "MPC_YAWRAUTO_ACC": 20.0,
                        "NAV_ACC_RAD": 2.0, "COM_OF_LOSS_T": 1.0, "MNT_MODE_IN": 4, "MNT_MODE_OUT": 0,
                        "MNT_MIN_PITCH": -45.0, "MNT_MAX_PITCH": 45.0, "MNT_RANGE_YAW": 360.0,
                        "MNT_RATE_PITCH": 30.0, "MNT_RATE_YAW": 30.0, "MNT_TAU": 0.3, "MNT_DO_STAB": 0,
                        "MC_ROLL_P": 4.0, "MC_PITCH_P": 4.0}}  # the attitude loop (1/P: its lag)
# PX4's integer parameters (MAV_PARAM_TYPE_INT32), whose bytes it packs into PARAM_VALUE's float field;
# a PARAM_SET in the other type is refused (mavlink_parameters.cpp: "param types mismatch").
PX4_INT_PARAMS = {"COM_OBL_RC_ACT", "NAV_RCL_ACT", "NAV_DLL_ACT", "MNT_MODE_IN", "MNT_MODE_OUT", "COM_RC_IN_MODE",
                  "MNT_DO_STAB"}
PARAM_ERROR_DOES_NOT_EXIST = 1  # MAV_PARAM_ERROR: PX4 SITL answers a read of an unknown name with it
INT32, REAL32 = 6, 9

# ArduPilot's AP_Mission::sanity_check_params: which params may be NaN (bit i = param i+1), per
# command; any other NaN, and any infinity, is refused with MAV_MISSION_INVALID_PARAM1 + i.
ARDUPILOT_NAN_ALLOWED = {16: 0b1000, 17: 0b1000, 21: 0b1000, 22: 0b1000, 84: 0b1000, 85: 0b1100}
MAV_MISSION_INVALID_PARAM1 = 5

# PX4 as its SITL showed it (docs/autopilots.md, PX4 readiness): heartbeat system_status UNINIT until
# its checks pass, then STANDBY (ACTIVE armed, CRITICAL in a failsafe); ESTIMATOR_STATUS flags without
# a horizontal position until then (0xe5, then 0x3ff); an arm before then TEMPORARILY_REJECTED with
# its reasons as STATUSTEXT; every DO_SET_MODE acknowledged twice (ACCEPTED by its MAVLink receiver at
# once, then commander's verdict), MISSION refused for now just after arming.
PX4_UNINIT, PX4_STANDBY, PX4_ACTIVE, PX4_CRITICAL = 0, 3, 4, 5
PX4_FLAGS_SETTLING, PX4_FLAGS_READY = 0xE5, 0x3FF
PX4_ARM_REFUSED = ("Preflight Fail: heading estimate invalid", "Arming denied: Resolve system health failures first")
PX4_OFFBOARD, PX4_HOLD, PX4_RTL, PX4_LAND = (6 << 16), (4 | 3 << 8) << 16, (4 | 5 << 8) << 16, (4 | 6 << 8) << 16
PX4_MISSION = (4 | 4 << 8) << 16
PX4_MISSION_CHECK_S = 0.1  # after arming, until its navigator has checked the mission again (SITL: 0.1 s)
# COM_OBL_RC_ACT -> the mode an OFFBOARD loss goes to (Failsafe::fromOffboardLossActParam); 0-2 need RC,
# which a vehicle without one replaces by NAV_RCL_ACT (1 Hold, 2 Return, 3 Land).
PX4_OBL_MODES = {3: PX4_RTL, 4: PX4_LAND, 5: PX4_HOLD}
PX4_RCL_MODES = {1: PX4_HOLD, 2: PX4_RTL, 3: PX4_LAND}
MISSION_FLIGHT_S = 0.3  # how long the peer takes to fly a started mission
TERRAIN_REQUEST_PERIOD_S = 0.1  # AP_Terrain's is 2 s; the tests wait less


class Terrain:
    """AP_Terrain's database as the vehicle keeps it (libraries/AP_Terrain, ported here on its own,
    so that the tests check fly's placement of the ground against the vehicle's): grids of 28 x 32
    int16 heights whose SW corner is a whole number of grid steps from the degree below, a cache of
    TERRAIN_CACHE_SZ of them (the least recently used goes), TERRAIN_DATA kept only for a cached grid."""

    LATLON_TO_M, LATLON_TO_M_INV = 0.011131884502145034, 89.83204953368922
    SIZE_X, SIZE_Y, STEP_X, STEP_Y = 28, 32, 24, 28
    CACHE = 12
    MARGIN = 5  # TERRAIN_MARGIN 0.05 m * 100, in 1e-7 degrees (TERRAIN_LATLON_EQUAL)

    def __init__(self, spacing: int):
        self.spacing = spacing
        self.grids: dict = {}  # (lat, lon) -> {"bitmap", "height", "used"}
        self.clock = 0

    @staticmethod
    def _scale(lat_e7) -> float:
        return max(math.cos(math.radians(lat_e7 * 1e-7)), 0.01)

    def offset_from_degree(self, lat: int, lng: int):
        """The degree SW of a point (1e-7 degrees) and the point's (north, east) metres from it."""
        lat_deg = int((lat - 9999999 if lat < 0 else lat) / 1e7)  # C's division truncates
        lon_deg = int((lng - 9999999 if lng < 0 else lng) / 1e7)
        ref_lat, ref_lng = lat_deg * 10_000_000, lon_deg * 10_000_000
        return (ref_lat, ref_lng), ((lat - ref_lat) * self.LATLON_TO_M,
                                    (lng - ref_lng) * self.LATLON_TO_M * self._scale((lat + ref_lat) / 2))

    def info(self, lat: int, lng: int):
        """calculate_grid_info: (grid corner lat, lon), idx_x, idx_y, frac_x, frac_y."""
        (ref_lat, ref_lng), (off_x, off_y) = self.offset_from_degree(lat, lng)
        s = self.spacing
        idx_x, idx_y = int(off_x / s), int(off_y / s)
        gx, gy = idx_x // self.STEP_X, idx_y // self.STEP_Y
        corner = self._offset(ref_lat, ref_lng, gx * self.STEP_X * s, gy * self.STEP_Y * s)
        return corner, idx_x % self.STEP_X, idx_y % self.STEP_Y, (off_x - idx_x * s) / s, (off_y - idx_y * s) / s

    def _offset(self, lat: int, lng: int, north: float, east: float) -> tuple[int, int]:
        """Location::offset_latlng."""
        dlat = int(north * self.LATLON_TO_M_INV)
        dlng = int((east * self.LATLON_TO_M_INV) / self._scale(lat + dlat / 2))
        return lat + dlat, lng + dlng

    def grid(self, corner):
        self.clock += 1
        for key, g in self.grids.items():
            if abs(key[0] - corner[0]) <= self.MARGIN and abs(key[1] - corner[1]) <= self.MARGIN:
                g["used"] = self.clock
                return g
        if len(self.grids) >= self.CACHE:
            del self.grids[min(self.grids, key=lambda k: self.grids[k]["used"])]
        g = {"bitmap": 0, "height": [[0] * self.SIZE_Y for _ in range(self.SIZE_X)], "used": self.clock}
        self.grids[corner] = g
        return g

    def height_amsl(self, lat: int, lng: int) -> float | None:
        corner, ix, iy, fx, fy = self.info(lat, lng)
        g = self.grid(corner)
        cells = [(ix, iy), (ix, iy + 1), (ix + 1, iy), (ix + 1, iy + 1)]
        if not all(g["bitmap"] >> ((x // 4) * 8 + y // 4) & 1 for x, y in cells):
            return None
        h = g["height"]
        a = (1 - fx) * h[ix][iy] + fx * h[ix + 1][iy]
        b = (1 - fx) * h[ix][iy + 1] + fx * h[ix + 1][iy + 1]
        return (1 - fy) * a + fy * b

    def around(self, lat: int, lng: int) -> None:
        """update_surrounding_tiles: the grids 0.7 of a grid around the vehicle, and its own."""
        for x in (-1, 0, 1):
            for y in (-1, 0, 1):
                self.height_amsl(*self._offset(lat, lng, x * self.SIZE_X * 0.7 * self.spacing,
                                               y * self.SIZE_Y * 0.7 * self.spacing))

    def missing(self):
        """The first cached grid with blocks missing: (lat, lon, mask), or None."""
        full = (1 << 56) - 1
        for (lat, lng), g in self.grids.items():
            if g["bitmap"] != full:
                return lat, lng, full & ~g["bitmap"]
        return None

    def data(self, msg) -> None:
        if msg.grid_spacing != self.spacing or msg.gridbit >= 56:
            return
        for (lat, lng), g in self.grids.items():
            if abs(lat - msg.lat) <= self.MARGIN and abs(lng - msg.lon) <= self.MARGIN:
                x0, y0 = (msg.gridbit // 8) * 4, (msg.gridbit % 8) * 4
                for x in range(4):
                    for y in range(4):
                        g["height"][x0 + x][y0 + y] = msg.data[x * 4 + y]
                g["bitmap"] |= 1 << msg.gridbit
                return

    def statistics(self) -> tuple[int, int]:
        """get_statistics: (pending, loaded) blocks over the cache."""
        loaded = sum(bin(g["bitmap"]).count("1") for g in self.grids.values())
        return 56 * len(self.grids) - loaded, loaded


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PtyLink(mavutil().mavfile):
    """The vehicle's end of a serial link: the master side of a pseudo-terminal, whose slave side
    (`device`) the GCS opens as it would a USB telemetry radio."""

    clients = True  # always someone on the line, as udpin's clients once one has spoken

    def __init__(self):
        import tty

        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo or line editing before the GCS's pyserial sets raw mode itself
        self.device = os.ttyname(self._slave)
        super().__init__(self.master, self.device, source_system=1, source_component=1)

    def recv(self, n=None) -> bytes:
        if not select.select([self.master], [], [], 0)[0]:
            return b""
        return os.read(self.master, n or 4096)

    def write(self, buf) -> None:
        os.write(self.master, buf)

    def close(self) -> None:
        os.close(self.master)
        os.close(self._slave)


@dataclass
class Faults:
    drop_requests: set = field(default_factory=set)  # seqs whose first request is lost
    duplicate_requests: set = field(default_factory=set)  # seqs requested twice
    out_of_order: set = field(default_factory=set)  # seqs s for which s+1 is requested first
    nack_at: int | None = None  # NACK (nack_code) on receiving this item
    nack_code: int = 4  # MAV_MISSION_NO_SPACE
    mission_silent: bool = False  # never answers the mission protocol
    legacy_requests: bool = False  # asks with MISSION_REQUEST (id 40) like ArduCopter
    ardupilot_readback: bool = False  # read-back normalised like ArduCopter (frames, home, params)
    silent_after: float | None = None  # seconds after the first setpoint: sends nothing (lost link)
    position_silent_after: float | None = None  # seconds after the first setpoint: no more positions
    drift_after: float | None = None  # seconds after the first setpoint: reported position drifts
    drift: tuple = (0.0, 0.0, 0.0)  # NED m added to the reported position
    mode_change_after: float | None = None  # seconds after the first setpoint: a pilot switches mode
    mode_change_to: int = 5  # ArduCopter LOITER
    terrain_data_lost: bool = False  # every TERRAIN_DATA is lost on the way (the vehicle keeps asking)
    refuse_modes: set = field(default_factory=set)  # custom modes a DO_SET_MODE is DENIED (once acknowledged)


@dataclass
class Record:
    t: float
    msg: object


class Peer:
    def __init__(self, autopilot: int = ARDUPILOT, faults: Faults | None = None, *,
                 ekf_origin=(47.3977, 8.5456, 488.0), home_local=(0.0, 0.0, 0.0), position=(0.0, 0.0, 0.0),
                 armed: bool = False, params: dict | None = None, heartbeat_period: float = 0.1,
                 send_origin: bool = True, send_home: bool = True, origin_after: float = 0.0,
                 position_after: float = 0.0, serial: bool = False, estimate_after: float = 0.0,
                 checks_after: float | None = None):
        self.port = free_udp_port()
        self.autopilot = autopilot
        self.faults = faults or Faults()
        self.ekf_origin = ekf_origin
        self.home_local = tuple(home_local)
        self.position = list(position)  # NED from the EKF origin
        self.armed = armed
        self.custom_mode = 0
        # a parameter given as None is one this vehicle does not have
        self.params = {k: v for k, v in {**DEFAULT_PARAMS[autopilot], **(params or {})}.items() if v is not None}
        self.heartbeat_period = heartbeat_period
        self.send_origin = send_origin
        self.mission_started: float | None = None
        self.send_home = send_home
        # A vehicle getting ready, as an ArduCopter after boot: its EKF origin comes first, its home and
        # local position later (seconds after the peer starts; inf: never).
        self.origin_after = origin_after
        self.position_after = position_after
        self.estimate_after = estimate_after  # PX4: its heading and position estimate
        self.checks_after = estimate_after if checks_after is None else checks_after  # and its arming checks
        self.boot = clock.monotonic()
        self.last_setpoint: float | None = None
        self.armed_at = -math.inf
        self.offboard_lost: tuple[float, int] | None = None  # PX4: (when, mode it went to)
        self.missions: dict[int, list] = {0: [], 1: []}  # mission_type -> stored MISSION_ITEM_INT fields
        self.setpoints: list[Record] = []
        self.gimbal: list[Record] = []  # the gimbal commands the vehicle takes
        self.gimbal_primary: tuple[int, int] | None = None  # PX4: who its gimbal manager listens to
        self.param_reads: list[str] = []  # PARAM_REQUEST_READ names, in order
        self.commands: list[Record] = []
        self.requests_sent: list[tuple[str, int]] = []
        self.acks_received: list[int] = []  # MISSION_ACK types the GCS sent
        self.acks_sent: list[int] = []  # the commands of the COMMAND_ACKs sent
        self.param_sets: list[tuple] = []  # (name, value, when) of each PARAM_SET taken
        self.first_setpoint: float | None = None
        self.intervals: dict[int, float] = {}  # SET_MESSAGE_INTERVAL: message id -> us
        self.terrain = Terrain(int(self.params.get("TERRAIN_SPACING", 100))) if autopilot == ARDUPILOT else None
        self.terrain_requests: list = []  # (lat, lon, mask) sent
        self.terrain_data: list = []  # TERRAIN_DATA received
        self._next_terrain = 0.0
        self._upload = None
        self._asked: dict[int, int] = {}
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self.conn = (PtyLink() if serial else
                     mavutil().mavlink_connection(f"udpin:127.0.0.1:{self.port}", source_system=1,
                                                  source_component=1))
        self._thread = threading.Thread(target=self._run, daemon=True)

    @property
    def url(self) -> str:
        if isinstance(self.conn, PtyLink):
            return f"{self.conn.device}:115200"
        return f"udpout:127.0.0.1:{self.port}"

    def __enter__(self) -> Peer:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.conn.close()

    # ---- what the tests read
    def wait_until(self, condition, timeout: float = 1.0) -> bool:
        """UDP is asynchronous: let the peer's thread catch up with what was just sent."""
        deadline = clock.monotonic() + timeout
        while not condition():
            if clock.monotonic() > deadline:
                return False
            clock.sleep(0.005)
        return True

    def modes(self) -> list[int]:
        """DO_SET_MODE custom modes commanded, in order (PX4: (main, sub) packed as the heartbeat's)."""
        return [self._custom_mode(r.msg) for r in self.commands if r.msg.command == 176]

    def command_ids(self) -> list[int]:
        return [r.msg.command for r in self.commands]

    # ---- the simulation
    @property
    def mav(self):
        return self.conn.mav

    def _custom_mode(self, cmd) -> int:
        if self.autopilot == PX4:
            return (int(cmd.param2) << 16) | (int(cmd.param3) << 24)
        return int(cmd.param2)

    def _after(self, delay: float | None, now: float) -> bool:
        return delay is not None and self.first_setpoint is not None and now - self.first_setpoint > delay

    def _silent(self, now: float) -> bool:
        return self._after(self.faults.silent_after, now)

    def _ready(self, after: float) -> bool:
        return clock.monotonic() - self.boot >= after

    def _run(self) -> None:
        boot = self.boot
        next_hb = next_pos = 0.0
        while not self._stop.is_set():
            now = clock.monotonic()
            silent = self._silent(now)
            if self._after(self.faults.mode_change_after, now):
                self.custom_mode = self.faults.mode_change_to
                self.faults.mode_change_after = None
            if self.conn.clients and not silent:
                if self.mission_started is not None and now - self.mission_started > MISSION_FLIGHT_S:
                    navs = [seq for seq, m in enumerate(self.missions[0]) if m.command == 16]
                    self.mav.mission_item_reached_send(max(navs, default=0))
                    self.mission_started = None
                if self.autopilot == PX4:
                    self._px4_offboard_loss(now)
                beat = now >= next_hb
                if beat:
                    base = 1 | (128 if self.armed else 0)
                    self.mav.heartbeat_send(2, self.autopilot, base, self.custom_mode, self._system_status())
                    if self.autopilot == PX4:
                        flags = PX4_FLAGS_READY if self._ready(self.estimate_after) else PX4_FLAGS_SETTLING
                        self.mav.estimator_status_send(int((now - boot) * 1e6), flags, 0, 0, 0, 0, 0, 0, 0, 0)
                    next_hb = now + self.heartbeat_period
                # A position with every heartbeat: a vehicle falling silent is then always heard last
                # with a position, so that its silence is judged by its heartbeat, not by a race.
                if ((beat or now >= next_pos) and self._ready(self.position_after)
                        and not self._after(self.faults.position_silent_after, now)):
                    x, y, z = self._reported(now)
                    self.mav.local_position_ned_send(int((now - boot) * 1000), x, y, z, 0, 0, 0)
                    self.mav.global_position_int_send(int((now - boot) * 1000), 0, 0, 0, int(-z * 1000),
                                                      0, 0, 0, 0)
                    next_pos = now + 0.05
            if self.conn.clients and not silent:
                self._terrain_update(now)
            msg = self.conn.recv_msg()
            if msg is None:
                self.conn.select(0.005)
                continue
            if silent and msg.get_type() == "COMMAND_LONG":
                with self._lock:
                    self.commands.append(Record(now, msg))  # heard, never answered
                continue
            if silent or msg.get_type() == "BAD_DATA":
                continue
            handler = getattr(self, "_on_" + msg.get_type(), None)
            if handler is not None:
                handler(msg, now)

    def _system_status(self) -> int:
        if self.autopilot != PX4:
            return 4
        if self.armed:
            return PX4_CRITICAL if self.offboard_lost is not None else PX4_ACTIVE
        return PX4_STANDBY if self._ready(self.checks_after) else PX4_UNINIT

    def _px4_offboard_loss(self, now: float) -> None:
        """Commander's offboard loss: no setpoint for COM_OF_LOSS_T in OFFBOARD, and the failsafe mode,
        chosen again from the parameters for as long as it lasts (on PX4 SITL, COM_OBL_RC_ACT set back to
        0 during the hold turned it into RTL); a mode commanded since ends it."""
        action = int(self.params["COM_OBL_RC_ACT"])
        mode = PX4_OBL_MODES.get(action, PX4_RCL_MODES.get(int(self.params["NAV_RCL_ACT"]), PX4_HOLD))
        if self.offboard_lost is not None:
            self.custom_mode = mode
            return
        if self.custom_mode != PX4_OFFBOARD or self.last_setpoint is None:
            return
        if now - self.last_setpoint > self.params["COM_OF_LOSS_T"]:
            self.custom_mode = mode
            self.offboard_lost = (now, mode)

    def location_e7(self) -> tuple[int, int]:
        import pymap3d

        lat, lon, _ = pymap3d.ned2geodetic(*self.position, *self.ekf_origin)
        return int(round(lat * 1e7)), int(round(lon * 1e7))

    def _terrain_enabled(self) -> bool:
        return self.terrain is not None and self.params.get("TERRAIN_ENABLE") == 1

    def _terrain_update(self, now: float) -> None:
        """AP_Terrain::update and send_request: the grids home and around the vehicle, and a request
        for what a cached grid lacks when the GCS asked for TERRAIN_REQUEST."""
        if not self._terrain_enabled() or now < self._next_terrain or not self._ready(self.position_after):
            return
        self._next_terrain = now + TERRAIN_REQUEST_PERIOD_S
        self.terrain.around(*self.location_e7())
        if self.intervals.get(133, 0) > 0:
            missing = self.terrain.missing()
            if missing is not None:
                self.terrain_requests.append(missing)
                self.mav.terrain_request_send(missing[0], missing[1], self.terrain.spacing, missing[2])

    def _on_TERRAIN_DATA(self, msg, now) -> None:
        self.terrain_data.append(msg)
        if self._terrain_enabled() and not self.faults.terrain_data_lost:
            self.terrain.data(msg)

    def _on_TERRAIN_CHECK(self, msg, now) -> None:
        if not self._terrain_enabled():
            return
        h = self.terrain.height_amsl(msg.lat, msg.lon)
        pending, loaded = self.terrain.statistics()
        self.mav.terrain_report_send(msg.lat, msg.lon, 0 if h is None else self.terrain.spacing,
                                     0.0 if h is None else h, 0.0, pending, loaded)

    def _reported(self, now: float):
        x, y, z = self.position
        f = self.faults
        if self._after(f.drift_after, now):
            x, y, z = x + f.drift[0], y + f.drift[1], z + f.drift[2]
        return x, y, z

    def _ack(self, command: int, result: int = 0) -> None:
        self.acks_sent.append(command)
        self.mav.command_ack_send(command, result)

    def _px4_mode_refused(self, mode: int, now: float) -> bool:
        """Commander's verdict, when a refusal: a fault's DENIED, or MISSION within PX4_MISSION_CHECK_S of
        arming (its navigator checks the mission again on arming), TEMPORARILY_REJECTED with a STATUSTEXT."""
        if mode in self.faults.refuse_modes:
            self._ack(176, 2)  # MAV_RESULT_DENIED
            return True
        if mode == PX4_MISSION and self.armed and now - self.armed_at < PX4_MISSION_CHECK_S:
            self._statustext(2, "Switching to Mission is currently not available")
            self._ack(176, 1)
            return True
        return False

    def _statustext(self, severity: int, text: str) -> None:
        """As PX4 sends a text longer than the field: 50-character chunks of one id."""
        self._text_id = getattr(self, "_text_id", 0) + 1
        chunks = [text[i:i + 50] for i in range(0, len(text), 50)]
        for seq, chunk in enumerate(chunks):
            self.mav.statustext_send(severity, chunk.encode(), self._text_id if len(chunks) > 1 else 0, seq)

    def _on_COMMAND_LONG(self, msg, now) -> None:
        with self._lock:
            self.commands.append(Record(now, msg))
        cmd = msg.command
        if cmd == 176 and self.autopilot == PX4:
            self._ack(cmd)  # mavlink_receiver's ACCEPTED as it passes the command on; commander's verdict follows
            if self._px4_mode_refused(self._custom_mode(msg), now):
                return
        elif cmd == 176 and self._custom_mode(msg) in self.faults.refuse_modes:
            self._ack(cmd, 2)  # MAV_RESULT_DENIED
            return
        if cmd == 176:
            self.custom_mode = self._custom_mode(msg)
            self.offboard_lost = None
            if self.autopilot == PX4 and self.custom_mode == PX4_MISSION:  # MISSION flies it
                self.mission_started = now
        elif cmd == 400 and self.autopilot == PX4 and msg.param1 == 1 and not self._ready(self.checks_after):
            for text in PX4_ARM_REFUSED:
                self._statustext(2, text)  # MAV_SEVERITY_CRITICAL
            self._ack(cmd, 1)  # MAV_RESULT_TEMPORARILY_REJECTED
            return
        elif cmd == 400:
            self.armed = msg.param1 == 1
            self.armed_at = now
        elif cmd == 22:
            self.position[2] = -msg.param7 + self.home_local[2]
        elif cmd == 512:
            self._send_requested(int(msg.param1))
        elif cmd == 511:
            self.intervals[int(msg.param1)] = msg.param2
        elif cmd == 1001 and self.autopilot == PX4:
            # DO_GIMBAL_MANAGER_CONFIGURE: PX4's gimbal takes angles from the primary control it names.
            self.gimbal_primary = (int(msg.param1), int(msg.param2))
        elif cmd == 300:
            # MISSION_START: the vehicle switches to its mission mode and (at once) flies it.
            self.custom_mode = 3 if self.autopilot == ARDUPILOT else (4 << 16) | (4 << 24)
            self.mission_started = now
        self._ack(cmd)

    def _send_requested(self, msg_id: int) -> None:
        lat, lon, alt = self.ekf_origin
        if msg_id == 49 and self.send_origin and self._ready(self.origin_after):
            self.mav.gps_global_origin_send(int(lat * 1e7), int(lon * 1e7), int(alt * 1000))
        elif msg_id == 242 and self.send_home and self._ready(self.position_after):
            hlat, hlon, halt = self.home_geodetic()
            self.mav.home_position_send(int(hlat * 1e7), int(hlon * 1e7), int(halt * 1000),
                                        *self.home_local, [1, 0, 0, 0], 0, 0, 0)

    def home_geodetic(self):
        import pymap3d

        n, e, d = self.home_local
        lat, lon, alt = self.ekf_origin
        return pymap3d.ned2geodetic(n, e, d, lat, lon, alt)

    def _param_type(self, name: str) -> int:
        return INT32 if self.autopilot == PX4 and name in PX4_INT_PARAMS else REAL32

    def _send_param(self, name: str) -> None:
        value, kind = float(self.params[name]), self._param_type(name)
        if kind == INT32:
            value = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        self.mav.param_value_send(name.encode(), value, kind, len(self.params), 0)

    def _on_PARAM_REQUEST_READ(self, msg, now) -> None:
        self.param_reads.append(msg.param_id)
        if msg.param_id in self.params:
            self._send_param(msg.param_id)
        elif self.autopilot == PX4:  # ArduPilot says nothing
            self.mav.param_error_send(msg.get_srcSystem(), msg.get_srcComponent(), msg.param_id.encode(),
                                      msg.param_index, PARAM_ERROR_DOES_NOT_EXIST)

    def _on_PARAM_SET(self, msg, now) -> None:
        name, kind = msg.param_id, self._param_type(msg.param_id)
        if msg.param_type != kind:
            return  # PX4 answers with PARAM_ERROR, not PARAM_VALUE
        value = msg.param_value
        if kind == INT32:
            value = struct.unpack("<i", struct.pack("<f", value))[0]
        self.params[name] = value
        self.param_sets.append((name, value, now))
        self._send_param(name)

    def _on_SET_POSITION_TARGET_LOCAL_NED(self, msg, now) -> None:
        with self._lock:
            self.setpoints.append(Record(now, msg))
        if self.first_setpoint is None:
            self.first_setpoint = now
        self.last_setpoint = now
        if msg.type_mask & 7 == 0:
            self.position = [msg.x, msg.y, msg.z]

    def _on_GIMBAL_MANAGER_SET_PITCHYAW(self, msg, now) -> None:
        if self.autopilot == PX4:
            return  # PX4's MAVLink receiver has no handler for it (mavlink_receiver.cpp)
        with self._lock:
            self.gimbal.append(Record(now, msg))

    def _on_GIMBAL_MANAGER_SET_ATTITUDE(self, msg, now) -> None:
        """PX4 takes the angles from its primary control only (InputMavlinkGimbalV2::_process_set_attitude)."""
        if self.autopilot != PX4 or self.gimbal_primary != (msg.get_srcSystem(), msg.get_srcComponent()):
            return
        with self._lock:
            self.gimbal.append(Record(now, msg))

    # ---- mission protocol, vehicle side
    def _request(self, seq: int, mission_type: int) -> None:
        f = self.faults
        asked = self._asked.get(seq, 0)
        self._asked[seq] = asked + 1
        if seq in f.drop_requests and asked == 0:
            self.requests_sent.append(("dropped", seq))
            return
        if seq in f.out_of_order and asked == 0 and seq + 1 < self._upload["count"]:
            self._send_request(seq + 1, mission_type)
        self._send_request(seq, mission_type)
        if seq in f.duplicate_requests and asked == 0:
            self._send_request(seq, mission_type)

    def _send_request(self, seq: int, mission_type: int) -> None:
        self.requests_sent.append(("legacy" if self.faults.legacy_requests else "int", seq))
        if self.faults.legacy_requests:
            self.mav.mission_request_send(255, 190, seq, mission_type)
        else:
            self.mav.mission_request_int_send(255, 190, seq, mission_type)

    def _on_MISSION_COUNT(self, msg, now) -> None:
        if self.faults.mission_silent:
            return
        # Faults fire once per seq over the peer's life, so a restarted upload gets through.
        self._upload = {"type": msg.mission_type, "count": msg.count, "items": []}
        if msg.count == 0:
            self.missions[msg.mission_type] = []
            self._upload = None
            self.mav.mission_ack_send(255, 190, 0, msg.mission_type)
            return
        self._request(0, msg.mission_type)

    def _on_MISSION_ITEM_INT(self, msg, now) -> None:
        up = self._upload
        if up is None or msg.mission_type != up["type"]:
            return
        expected = len(up["items"])
        if msg.seq != expected:
            self._request(expected, up["type"])
            return
        refusal = self._refusal(msg)
        if self.faults.nack_at == msg.seq or refusal is not None:
            self._upload = None
            code = self.faults.nack_code if refusal is None else refusal
            self.mav.mission_ack_send(255, 190, code, msg.mission_type)
            return
        up["items"].append(msg)
        if len(up["items"]) == up["count"]:
            self.missions[up["type"]] = up["items"]
            self._upload = None
            self.mav.mission_ack_send(255, 190, 0, msg.mission_type)
        else:
            self._request(expected + 1, up["type"])

    def _refusal(self, msg) -> int | None:
        if self.autopilot != ARDUPILOT or msg.mission_type != 0:
            return None
        allowed = ARDUPILOT_NAN_ALLOWED.get(msg.command, 0)
        for i, p in enumerate((msg.param1, msg.param2, msg.param3, msg.param4)):
            if math.isinf(p) or (math.isnan(p) and not allowed >> i & 1):
                return MAV_MISSION_INVALID_PARAM1 + i
        return None

    def _on_MISSION_REQUEST_LIST(self, msg, now) -> None:
        if self.faults.mission_silent:
            return
        self.mav.mission_count_send(255, 190, len(self.missions[msg.mission_type]), msg.mission_type)

    def _on_MISSION_REQUEST_INT(self, msg, now) -> None:
        stored = self.missions[msg.mission_type]
        if self.faults.mission_silent or not 0 <= msg.seq < len(stored):
            return
        m = stored[msg.seq]
        frame, params, x, y, z = m.frame, [m.param1, m.param2, m.param3, m.param4], m.x, m.y, m.z
        if self.faults.ardupilot_readback:
            frame = {6: 3, 5: 0, 2: 0}.get(frame, frame)
            if m.command == 16:
                params = [float(int(params[0])), 0.0, 0.0, 0.0]
            if m.command == 1000:  # AP_Mission keeps gimbal angles and rates as integers
                params = [0.0 if math.isnan(p) else float(int(p)) for p in params]
            if msg.seq == 0 and msg.mission_type == 0:
                lat, lon, alt = self.home_geodetic()
                frame, x, y, z = 0, int(lat * 1e7), int(lon * 1e7), float(alt)
        autocontinue = m.autocontinue
        if self.faults.ardupilot_readback and msg.mission_type == 1:
            # MissionItemProtocol_Fence::get_item_as_mission_item: param1, x, y and the command only.
            frame, params, z, autocontinue = 0, [params[0], 0.0, 0.0, 0.0], 0.0, 0
        self.mav.mission_item_int_send(255, 190, msg.seq, frame, m.command, m.current, autocontinue,
                                       *params, x, y, z, msg.mission_type)

    _on_MISSION_REQUEST = _on_MISSION_REQUEST_INT

    def _on_MISSION_ACK(self, msg, now) -> None:
        self.acks_received.append(msg.type)


def angle_close(a: float, b: float, tol: float = 1e-4) -> bool:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi) < tol
