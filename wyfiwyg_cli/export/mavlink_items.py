"""A WaypointPlan as MAVLink mission items (shared by the .plan and WPL writers and the uploader).

Item order per waypoint, following how autopilots run missions: DO and CONDITION items between two NAV
items run when the later NAV item starts (ArduPilot's AP_Mission::advance_current_nav_cmd starts the
first of them, then advance_current_do_cmd the rest, one after the other; ArduCopter's log shows
"Reached command #2, Mission: 3 GimbalPitchYaw, Mission: 5 WP, Mission: 4 CondYaw"), that is once the
earlier waypoint is reached. So the items of the leg arriving at waypoint i (its speed, its gimbal
pitch, its heading) come right before waypoint i's NAV_WAYPOINT, and what must happen on arrival at a
waypoint (start or stop recording) right after it. ArduPilot gets CONDITION_YAW with a rate that
spreads the turn over the leg (the linear heading of the engine model), last: it is a condition and
holds back what follows until the turn is done, and it starts after the NAV item has set its own yaw
mode; `fly` sets WP_YAW_BEHAVIOR to 0 so that no waypoint re-aims the vehicle. PX4 rejects
CONDITION_YAW and spline items, so it gets only the yaw of the waypoint itself. ArduPilot refuses NaN
in most parameters (AP_Mission::sanity_check_params) and ignores the rates of
DO_GIMBAL_MANAGER_PITCHYAW once angles are given, so its rates are 0; PX4 keeps MAVLink's "NaN:
ignore". ArduPilot's home (seq 0) is not an item here: the uploader and the WPL writer add it.
"""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import enu_to_geodetic, wrap_deg_180, wrap_deg_360
from wyfiwyg_cli.export.waypoints import WaypointPlan
from wyfiwyg_cli.mission.items import FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION, MissionItem

# MAV_CMD
NAV_WAYPOINT = 16
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
NAV_DELAY = 93
CONDITION_YAW = 115
DO_CHANGE_SPEED = 178
DO_MOUNT_CONTROL = 205
DO_GIMBAL_MANAGER_PITCHYAW = 1000
DO_GIMBAL_MANAGER_CONFIGURE = 1001
VIDEO_START_CAPTURE = 2500
NAV_SCRIPT_TIME = 42702
VIDEO_STOP_CAPTURE = 2501

COMMAND_NAMES = {
    NAV_WAYPOINT: "NAV_WAYPOINT", NAV_RETURN_TO_LAUNCH: "NAV_RETURN_TO_LAUNCH", NAV_LAND: "NAV_LAND",
    NAV_TAKEOFF: "NAV_TAKEOFF", NAV_DELAY: "NAV_DELAY", CONDITION_YAW: "CONDITION_YAW",
    DO_CHANGE_SPEED: "DO_CHANGE_SPEED",
    DO_MOUNT_CONTROL: "DO_MOUNT_CONTROL", DO_GIMBAL_MANAGER_PITCHYAW: "DO_GIMBAL_MANAGER_PITCHYAW",
    DO_GIMBAL_MANAGER_CONFIGURE: "DO_GIMBAL_MANAGER_CONFIGURE",
    VIDEO_START_CAPTURE: "VIDEO_START_CAPTURE", VIDEO_STOP_CAPTURE: "VIDEO_STOP_CAPTURE",
    NAV_SCRIPT_TIME: "NAV_SCRIPT_TIME",
}

SPEED_TYPE_GROUND = 1
MAV_MOUNT_MODE_MAVLINK_TARGETING = 2

FIRMWARES = ("ardupilot", "px4")
GIMBALS = ("auto", "manager", "mount", "none")
END_ACTIONS = ("hold", "rtl", "land")

# Climbing to less than this before the first leg is unsafe on grass and most take-off pads.
MIN_TAKEOFF_ALT_M = 2.5
# A leg's speed is only re-commanded when it changes by more than this (m/s).
SPEED_STEP = 0.05
NAN = float("nan")
# ArduPilot: a NAV_DELAY this long on arrival at the first waypoint before the shot starts, so that the
# vehicle stops and settles there (a waypoint followed by a waypoint is flown through at speed, and one
# counts as reached within WPNAV_RADIUS of the stopped target): on ArduCopter SITL without it the first
# leg began with the vehicle still closing in, lagging its target, and ran 1 s late. It also lets the
# first CONDITION_YAW finish: up to half a turn from the take-off heading at ATC_SLEW_YAW's 60 deg/s
# (3 s). With 2 s the valley mission left its first waypoint still 50 deg short, and the next, slow,
# CONDITION_YAW turned from there: 38 deg off for two minutes.
ARDUPILOT_SETTLE_S = 5.0
# MAVLink's DO_GIMBAL_MANAGER_CONFIGURE "set itself": the autopilot (MAV_SYS_ID, MAV_COMP_ID) in control.
SET_ITSELF = -2.0
# PX4: the first waypoint's hold (param1) before the shot starts. Without one PX4 flies through it (the
# next waypoint shapes the corner) and counts it reached within NAV_ACC_RAD: on PX4 SITL the shot began
# 2 m short of it, still at 2 m/s towards the take-off's side, and ran 4 s late. A hold brakes there
# (mission.cpp brake_for_hold) and turns to its yaw (MIS_YAW_ERR) before the hold counts.
PX4_SETTLE_S = 5.0
ROUTE_HOLD_S = 1.0  # at a waypoint of the take-off's route over keep-out objects (whole seconds: AP_Mission)


def _gimbal_item(kind: str, pitch_deg: float, firmware: str) -> MissionItem:
    if kind == "mount":
        return MissionItem(DO_MOUNT_CONTROL, FRAME_MISSION, (pitch_deg, 0.0, 0.0, 0.0),
                           z=MAV_MOUNT_MODE_MAVLINK_TARGETING)
    # ArduPilot applies an angle target from a mission item only when pitch and yaw are both set:
    # yaw 0 relative to the body with flags 0 is "pitch only", the body carries the heading.
    rate = 0.0 if firmware == "ardupilot" else NAN
    return MissionItem(DO_GIMBAL_MANAGER_PITCHYAW, FRAME_MISSION, (pitch_deg, 0.0, rate, rate))


def check_options(firmware: str, gimbal: str = "auto", end: str = "hold") -> None:
    """Exit 2 for an unknown --firmware, --gimbal or --end (before anything is planned)."""
    for option, value, choices in (("--firmware", firmware, FIRMWARES), ("--gimbal", gimbal, GIMBALS),
                                   ("--end", end, END_ACTIONS)):
        if value not in choices:
            raise InputError(f"{option}: expected one of {', '.join(choices)}, found {value!r}")


def mission_items(
    plan: WaypointPlan,
    origin,
    firmware: str,
    gimbal: str = "auto",
    end: str = "hold",
    video: bool = True,
    home_alt: float | None = None,
    route=None,
    script: MissionItem | None = None,
) -> list[MissionItem]:
    """Takeoff, the waypoints with speed, heading and gimbal, video start/stop, then the end action.
    Relative altitudes are above the vehicle's home: `home_alt` (m AMSL) when it is not the origin's.
    With a `route` (route.Route over keep-out objects) the take-off climbs to its crossing altitude
    and its waypoint above the first one comes before it. A `script` item (ardupilot_script: the
    shot played on board) follows the first waypoint and flies the shot instead of further ones."""
    check_options(firmware, gimbal, end)
    gimbal_kind = "manager" if gimbal == "auto" else gimbal
    wps = plan.waypoints
    via = route.via if route is not None else np.zeros((0, 3))
    enu = np.array([*via, *(w.position for w in wps)], dtype=float)
    lat, lon, _ = enu_to_geodetic(enu, origin)
    up = enu[:, 2] + (0.0 if home_alt is None else origin.alt - home_alt)
    takeoff = float(up[0]) if route is None else route.cruise + float(up[0] - enu[0, 2])
    # To a thousandth of a degree, as a ground station shows them (not 359.999995 for a heading of 0).
    headings = [round(float(wrap_deg_360(w.heading_deg)), 3) % 360.0 for w in wps]

    items = [MissionItem(NAV_TAKEOFF, FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, headings[0]),
                         x=origin.lat, y=origin.lon, z=max(takeoff, MIN_TAKEOFF_ALT_M))]
    if firmware == "px4" and gimbal_kind == "manager":
        # PX4's gimbal manager denies a mission's DO_GIMBAL_MANAGER_PITCHYAW (sent as the autopilot, 1/1)
        # unless the autopilot is its primary control: on PX4 SITL every one was ("GIMBAL_MANAGER_PITCHYAW
        # from 1/1 denied, in control: 0/0") and the camera kept the take-off's angles.
        items.append(MissionItem(DO_GIMBAL_MANAGER_CONFIGURE, FRAME_MISSION, (SET_ITSELF, SET_ITSELF, -1.0, -1.0)))
    # Stopped at (a hold), not flown through: a waypoint flown through is a corner cut, towards the object.
    items += [MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, (ROUTE_HOLD_S, 0.0, 0.0, headings[0]),
                          x=float(lat[k]), y=float(lon[k]), z=float(up[k])) for k in range(len(via))]
    lat, lon, up = lat[len(via):], lon[len(via):], up[len(via):]
    speed_now = None
    for i, w in enumerate(wps):
        if i > 0 and (speed_now is None or abs(w.speed - speed_now) > SPEED_STEP):
            items.append(MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, (SPEED_TYPE_GROUND, w.speed, -1.0, 0.0)))
            speed_now = w.speed
        if gimbal_kind != "none":
            items.append(_gimbal_item(gimbal_kind, w.gimbal_pitch_deg, firmware))
        if firmware == "ardupilot":
            items.append(_condition_yaw(plan, i, headings[i]))
        # The shot starts on arrival at the first waypoint: record its hold too, so wait after VIDEO_START.
        # ArduPilot stores NAV_WAYPOINT's hold as whole seconds (AP_Mission cmd.p1), NAV_DELAY's as a float.
        start_video = i == 0 and video
        delay = start_video or (firmware == "ardupilot" and (i == 0 or abs(w.hold_s - round(w.hold_s)) > 1e-3))
        hold = (0.0 if delay else w.hold_s) + (PX4_SETTLE_S if i == 0 and firmware == "px4" else 0.0)
        wait = w.hold_s
        items.append(MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, (hold, 0.0, 0.0, headings[i]),
                                 x=float(lat[i]), y=float(lon[i]), z=float(up[i])))
        if i == 0 and firmware == "ardupilot":
            # "Reached" is within WPNAV_RADIUS of a stopped target, the vehicle may still be closing in:
            # let it settle before the shot (and its recording) starts.
            items.append(MissionItem(NAV_DELAY, FRAME_MISSION, (ARDUPILOT_SETTLE_S, -1.0, -1.0, -1.0)))
        if start_video:
            items.append(MissionItem(VIDEO_START_CAPTURE, FRAME_MISSION, (0.0, 0.0, 0.0, 0.0)))
        if delay and wait > 0:
            items.append(MissionItem(NAV_DELAY, FRAME_MISSION, (wait, -1.0, -1.0, -1.0)))
    if script is not None:
        items.append(script)
    if video:
        items.append(MissionItem(VIDEO_STOP_CAPTURE, FRAME_MISSION, (0.0, 0.0, 0.0, 0.0)))
    if end == "rtl":
        items.append(MissionItem(NAV_RETURN_TO_LAUNCH, FRAME_MISSION))
    elif end == "land":
        items.append(MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, headings[-1]),
                                 x=float(lat[-1]), y=float(lon[-1]), z=0.0))
    check_finite(items)
    return items


def check_finite(items: list[MissionItem]) -> None:
    """Never write or send a mission item with a coordinate that is not a number."""
    for seq, it in enumerate(items):
        if not all(math.isfinite(v) for v in (it.x, it.y, it.z)):
            raise InputError(f"mission item {seq} ({COMMAND_NAMES.get(it.command, it.command)}): position "
                             f"{it.x}, {it.y}, {it.z} is not finite: the plan is damaged")


def _condition_yaw(plan: WaypointPlan, i: int, heading: float) -> MissionItem:
    """Turn to the waypoint's heading the short way, at the rate that takes the whole leg."""
    wps = plan.waypoints
    if i == 0:
        change, duration = 0.0, 0.0
    else:
        change = float(wrap_deg_180(wps[i].heading_deg - wps[i - 1].heading_deg))
        duration = wps[i].t - wps[i - 1].t - wps[i - 1].hold_s
    rate = abs(change) / duration if duration > 0 and change else 0.0  # 0: the autopilot's default rate
    direction = 1.0 if change >= 0 else -1.0
    return MissionItem(CONDITION_YAW, FRAME_MISSION, (heading, round(rate, 6), direction, 0.0))


def describe(item: MissionItem) -> str:
    """One line per item for dry runs and messages."""
    params = ", ".join("nan" if math.isnan(p) else f"{p:g}" for p in item.params)
    where = f" at {item.x:.7f},{item.y:.7f},{item.z:.1f}" if item.is_positional else ""
    return f"{COMMAND_NAMES.get(item.command, item.command)} ({params}){where}"
