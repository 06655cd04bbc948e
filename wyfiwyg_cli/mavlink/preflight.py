"""Preflight checks, each reported pass / fail / skipped, run before anything is sent to a vehicle.

They check the whole flight: the approach from where the vehicle is (or from the take-off point in a
dry run) to the first pose, the plan, and the end action. A check that needs a vehicle is skipped
when there is none (dry run) or the vehicle does not report what it needs.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from wyfiwyg_cli.base.geo import geodetic_to_enu

PASS, FAIL, SKIPPED = "pass", "fail", "skipped"
BAND_TOLERANCE = 1e-3  # of the band's range, as the planner checks its bounds
FENCE_TOLERANCE_M = 0.01
ANGLE_TOLERANCE = math.radians(0.5)  # gimbal ranges: parameters are whole degrees
JERK_WINDOW_S = 0.2  # s over which a stream's jerk is judged against the autopilot's shaping
G = 9.80665
FIRMWARE_NAMES = {"ardupilot": "ArduPilot", "px4": "PX4"}


@dataclass(frozen=True)
class Check:
    name: str
    status: str
    detail: str

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class FlightPlan:
    """What preflight looks at: the streamed or flown positions, in the shot's ENU frame."""

    setpoints: object  # legs.Setpoints: approach phases then the plan
    end: str
    mode: str
    arm: bool
    objects: tuple | list = ()  # the shot's keep-out objects (scene.keep_out)
    route: object = None  # route.Route of the approach over them
    firmware: str = "ardupilot"
    mission_clearance: object = None  # scene.Approach: a mission's closest to an object, as its engine flies it
    onboard: bool = False  # an ArduPilot mission that plays the setpoints on board (GUIDED's controller)
    gimbal: str = "auto"  # --gimbal: "none" flies no camera angles
    link_timeout_s: float = 3.0  # --link-timeout: fly holds after this long without a heartbeat


def failures(checks: list[Check]) -> list[Check]:
    return [c for c in checks if c.status == FAIL]


def run(shot, flight: FlightPlan, info=None, max_home_distance_m: float = 50.0,
        waypoint_plan=None, params: dict[str, float] | None = None, prediction=None,
        accept_timing: bool = False, tolerance_m: float | None = None, plan=None,
        accept_missed: bool = False) -> list[Check]:
    """All checks; `info` is the vehicle's VehicleInfo (None in a dry run), `params` what fly sets for
    the flight (raw ArduPilot units), so that the vehicle is judged as it will fly; `tolerance_m` the
    mission tolerance asked for (ArduPilot's waypoints may be chosen at a multiple of it); `plan` the
    PlanResult, whose keyframes are checked against the tolerance it was made with."""
    checks = [_origin(shot), _home(shot, info, max_home_distance_m)]
    if plan is not None:
        checks.append(_keyframes(plan, accept_missed))
    checks += [_band(shot, flight.setpoints), _fence(shot, flight.setpoints)]
    checks.append(_endurance(shot, flight, info))
    checks.append(_end_action(shot, flight.end, info))
    if flight.objects:
        home = home_enu(shot, info)
        checks.append(_keep_out(flight, home))
        if flight.end == "rtl":
            checks.append(_rtl_clearance("RTL clearance", flight.setpoints.position[-1:], None, home, flight, info))
        checks.append(_rtl_clearance("failsafe RTL", flight.setpoints.position, flight.setpoints, home, flight, info))
    if shot.terrain is not None:
        checks += _ground(shot, flight, info)
    checks.append(_speeds(flight.setpoints, info))
    # A mission played on board is flown by GUIDED's controller, as a stream is.
    control = "stream" if flight.onboard else flight.mode
    # ArduPilot's on-board script plays the camera whatever --gimbal says.
    gimbal = "auto" if flight.onboard else flight.gimbal
    checks.append(_capabilities(flight.setpoints, info, control, params or {}, shot.vehicle.drag, gimbal))
    if flight.mode == "stream" and info is not None and "COM_OF_LOSS_T" in info.capabilities:
        checks.append(_offboard_loss(flight, info))
    if flight.mode == "mission" and info is not None and info.firmware == "px4" and len(flight.setpoints.t) > 2:
        checks.append(_px4_mission(flight.setpoints, info, params or {}, accept_timing))
    if waypoint_plan is not None:
        checks.append(_waypoints(waypoint_plan))
    if prediction is not None:
        asked = waypoint_plan.tolerance_m if tolerance_m is None else tolerance_m
        checks.append(_timing(prediction, asked, accept_timing))
    checks.append(_frame(info))
    if flight.mode == "stream":
        checks.append(_arming(flight.arm, info))
    return checks


def _origin(shot) -> Check:
    o = shot.origin
    if o is None:
        return Check("origin", FAIL, "the shot has no origin (add one, or pass --origin LAT,LON,ALT)")
    return Check("origin", PASS, f"{o.lat:.7f}, {o.lon:.7f}, {o.alt:.1f} m AMSL")


def _home(shot, info, limit: float) -> Check:
    name = "origin near home"
    if info is None:
        return Check(name, SKIPPED, "needs a vehicle")
    if info.home is None or shot.origin is None:
        return Check(name, SKIPPED, "the vehicle reports no home position")
    home = geodetic_to_enu(info.home.lat, info.home.lon, info.home.alt, shot.origin)
    dist = float(np.hypot(home[0], home[1]))
    detail = f"home is {dist:.1f} m from the shot origin (limit {limit:g} m), {home[2]:+.1f} m in altitude"
    return Check(name, PASS if dist <= limit else FAIL, detail)


def _in_air(sp) -> np.ndarray:
    """The setpoints off the take-off climb, which necessarily starts on the ground, below any band."""
    in_air = np.ones(len(sp.t), bool)
    for name, a, b in sp.phases:
        if name == "climb":
            in_air &= ~((sp.t >= a - 1e-9) & (sp.t <= b + 1e-9))
    return in_air


def _band(shot, sp) -> Check:
    lim = shot.limits
    tol = BAND_TOLERANCE * (lim.max_altitude - lim.min_altitude)
    up = sp.position[_in_air(sp), 2]
    low, high = float(np.min(up)), float(np.max(up))
    ok = low >= lim.min_altitude - tol and high <= lim.max_altitude + tol
    return Check("altitude band", PASS if ok else FAIL,
                 f"flies {low:.1f} to {high:.1f} m, band {lim.min_altitude:g} to {lim.max_altitude:g} m")


def _fence(shot, sp) -> Check:
    g, h = shot.limits.halfplanes()
    if not len(h):
        return Check("fence", SKIPPED, "the shot has no fence or max_distance")
    excess = sp.position[:, :2] @ g.T - h
    worst = float(np.max(excess))
    if worst <= FENCE_TOLERANCE_M:
        return Check("fence", PASS, f"inside the fence with {max(-worst, 0.0):.1f} m to spare")
    first = int(np.argmax(np.max(excess, axis=1) > FENCE_TOLERANCE_M))
    return Check("fence", FAIL, f"{worst:.1f} m outside the fence, first at t = {sp.t[first]:.1f} s of the flight")


def home_enu(shot, info) -> np.ndarray:
    """The vehicle's home in the shot's frame (the origin without a vehicle)."""
    if info is not None and info.home is not None and shot.origin is not None:
        return np.asarray(geodetic_to_enu(info.home.lat, info.home.lon, info.home.alt, shot.origin), float)
    return np.zeros(3)


def _endurance(shot, flight, info) -> Check:
    from wyfiwyg_cli.mission.legs import exit_duration

    sp = flight.setpoints
    vehicle = shot.vehicle
    plan = sp.phase_duration("shot")
    approach = sum(b - a for phase, a, b in sp.phases if phase != "shot")
    home = home_enu(shot, info)
    leave = exit_duration(vehicle, flight.end, sp.position[-1], home)
    total = approach + plan + leave
    detail = (f"approach {approach:.0f} s + shot {plan:.0f} s + {flight.end} {leave:.0f} s = {total:.0f} s "
              f"of {vehicle.max_flight_time:.0f} s ({vehicle.name})")
    return Check("endurance", PASS if total <= vehicle.max_flight_time else FAIL, detail)


def _end_action(shot, end: str, info) -> Check:
    name = f"end action ({end})"
    if end == "hold":
        return Check(name, PASS, "holds at the last pose")
    if end == "land":
        return Check(name, PASS, "descends vertically from the last pose")
    if info is None:
        return Check(name, SKIPPED, "needs a vehicle (its RTL altitude)")
    if info.rtl_altitude is None:
        return Check(name, SKIPPED, "the vehicle reports no RTL altitude")
    param, alt = info.rtl_altitude
    lim = shot.limits
    if alt == 0:
        return Check(name, PASS, f"{param} = 0: returns at the altitude it is at")
    ok = lim.min_altitude <= alt <= lim.max_altitude
    return Check(name, PASS if ok else FAIL, f"returns at {alt:g} m ({param}), band {lim.min_altitude:g} to "
                                              f"{lim.max_altitude:g} m")


def _keep_out(flight, home: np.ndarray) -> Check:
    """The approach's route, the plan (as streamed, or as the mission is predicted to fly it) and a
    landing's descent against the keep-out objects, each grown by its clearance."""
    from wyfiwyg_cli.mission.route import keeps, object_words
    from wyfiwyg_cli.shotfile.scene import CLEARANCE_TOLERANCE_M, clips, closest_approach, segment_distance

    name = "keep-out"
    route = flight.route
    if route is not None and route.blocked:
        return Check(name, FAIL, route.blocked)
    sp = flight.setpoints
    objects = list(flight.objects)
    if flight.end == "land":
        last = sp.position[-1]
        ground = np.array([last[0], last[1], min(home[2], last[2])])
        d, _ = segment_distance(last[None], ground[None], objects, grown=False)
        short = d[0] - keeps(objects, last)
        if np.min(short) < -CLEARANCE_TOLERANCE_M:
            hit = objects[int(np.argmin(short))]
            return Check(name, FAIL, f"the landing descends from the last pose onto {object_words(hit)} (end with "
                                     "--end hold or rtl, or end the shot beside it)")
    # The approach's legs are the route's (judged by route_to); the plan is judged here.
    shot = _in_phase(sp, "shot")
    near = closest_approach(sp.position[shot], objects, legs=False)
    if clips(near):
        k = int(np.flatnonzero(shot)[near.index])
        return Check(name, FAIL, f"the flight comes {near.distance:.1f} m from {object_words(near.object)} (clearance "
                                 f"{near.object.clearance:g} m) at t = {sp.t[k]:.1f} s ({sp.phase_at(float(sp.t[k]))})")
    mission = flight.mission_clearance
    if clips(mission):
        from wyfiwyg_cli.export.formats import clearance_words

        engine = {"ardupilot": True, "px4": "PX4's mission engine"}.get(flight.firmware, False)
        return Check(name, FAIL, clearance_words(mission, engine)
                     + ", or fly --mode stream")
    if mission is not None and mission.margin < near.margin:
        near = mission
    over = ""
    if route is not None and route.over:
        over = (f"the approach crosses at {route.cruise:.1f} m, over "
                + ", ".join(object_words(o) for o in route.over) + "; ")
    if route is not None and route.around:
        over += (f"the approach turns at {len(route.points) - 4} corner(s) around "
                 + ", ".join(object_words(o) for o in route.around) + "; ")
    if route is not None and route.inside:
        over += ("the take-off point is inside " + ", ".join(object_words(o) for o in route.inside)
                 + " (left out of the approach); ")
    return Check(name, PASS, f"{over}closest {near.distance:.1f} m from {object_words(near.object)} (clearance "
                             f"{near.object.clearance:g} m)")


def _rtl_clearance(name: str, points, sp, home, flight, info) -> Check:
    """An RTL from the shot's end (`sp` None) or, for a failsafe, from any point of the flight, against
    the keep-out objects: the autopilot flies it at its own RTL altitude."""
    from wyfiwyg_cli.mission.route import RTL_CONE_SLOPE, RTL_DEFAULTS, object_words, rtl

    firmware = info.firmware if info is not None else flight.firmware
    default = RTL_DEFAULTS.get(firmware, RTL_DEFAULTS["ardupilot"])
    param, alt = info.rtl_altitude if info is not None and info.rtl_altitude is not None else default
    said = "" if info is not None and info.rtl_altitude is not None else \
        f", {FIRMWARE_NAMES.get(firmware, firmware)}'s default"
    cone = 0.0
    if firmware == "ardupilot":
        cone = info.capabilities.get("RTL_CONE_SLOPE", RTL_CONE_SLOPE) if info is not None else RTL_CONE_SLOPE
    back = rtl(points, home, list(flight.objects), alt, cone)
    where = "from the shot's end" if sp is None else "from any point of the flight"
    if not back.blocked:
        return Check(name, PASS, f"{param} {alt:g} m{said}: the return {where} clears every keep-out object")
    at = "" if sp is None else f" from t = {sp.t[back.index]:.1f} s ({sp.phase_at(float(sp.t[back.index]))})"
    fix = f"{param} >= {back.needed:.1f} m"
    if param == "RTL_ALT":
        fix += f" ({math.ceil(back.needed * 100 - 0.01)} cm)"
    if back.capped:
        fix += " and RTL_CONE_SLOPE 0 (its cone keeps the return lower near home)"
    return Check(name, FAIL, f"an RTL{at} at {param} {alt:g} m{said} crosses {object_words(back.object)}: it needs "
                             f"{fix}")


def _height_words(above: float) -> str:
    return f"{above:.1f} m above" if above >= 0 else f"{-above:.1f} m below"


def _ground(shot, flight, info) -> list[Check]:
    """The flight over the terrain model: the approach and the shot above the ground by the clearance
    (the climb off the take-off point apart), and an RTL from any point of it, which climbs to the
    vehicle's RTL altitude above home and flies straight back, above the ground all the way."""
    from wyfiwyg_cli.mission.route import RTL_DEFAULTS
    from wyfiwyg_cli.optimiser.ground import height_above

    sp, clearance = flight.setpoints, shot.limits.ground_clearance
    p = sp.position
    above = height_above(shot, p)
    low = int(np.argmin(np.where(_in_air(sp), above, np.inf)))
    tol = 0.05
    if above[low] >= clearance - tol:
        flown = Check("ground clearance", PASS, f"the flight keeps {above[low]:.1f} m above the terrain model's "
                      f"ground (limits.ground_clearance {clearance:g} m)")
    else:
        flown = Check("ground clearance", FAIL,
                      f"the flight comes {_height_words(float(above[low]))} the terrain model's ground at t = "
                      f"{sp.t[low]:.1f} s "
                      f"({sp.phase_at(float(sp.t[low]))}, east {p[low, 0]:.0f} m, north {p[low, 1]:.0f} m), under "
                      f"limits.ground_clearance {clearance:g} m: plan the shot over the model (terrain: PATH, or "
                      "plan --terrain)")
    firmware = info.firmware if info is not None else flight.firmware
    param, alt = info.rtl_altitude if info is not None and info.rtl_altitude is not None else \
        RTL_DEFAULTS.get(firmware, RTL_DEFAULTS["ardupilot"])
    home = home_enu(shot, info)
    every = max(1, int(round(1.0 / max(float(np.median(np.diff(sp.t))), 1e-3))))  # about one point a second
    start = p[::every]
    cap = info.capabilities if info is not None else {}
    if firmware == "ardupilot" and cap.get("RTL_ALT_TYPE") == 1 and cap.get("TERRAIN_ENABLE") == 1:
        rtl = _rtl_over_terrain(sp, every, above, param, alt, clearance, tol)
    else:
        rtl = _rtl_over_ground(shot, sp, start, home, param, alt, clearance, tol, every, firmware)
    checks = [flown, rtl]
    if firmware == "ardupilot":
        checks.append(_terrain_database(info))
    return checks


def _rtl_over_ground(shot, sp, start, home, param, alt, clearance, tol, every, firmware) -> Check:
    """An RTL that climbs to `alt` above home (or keeps a higher altitude) and flies straight home."""
    s = np.linspace(0.0, 1.0, 64)
    line = start[:, None, :2] + s[None, :, None] * (home[None, None, :2] - start[:, None, :2])
    ground = shot.terrain.height(line[..., 0], line[..., 1]) - shot.ground_alt  # in `up`
    need = ground.max(axis=1) + clearance - home[2]  # RTL_ALT above home that keeps the clearance
    cruise = np.maximum(start[:, 2] - home[2], alt)  # it climbs to RTL_ALT, or keeps a higher altitude
    short = need - cruise
    worst = int(np.argmax(short))
    how = " (PX4 has no terrain protocol: it returns at RTL_RETURN_ALT above home, in a straight line)" \
        if firmware == "px4" else ""
    if short[worst] <= tol:
        return Check("RTL over the ground", PASS, f"{param} {alt:g} m: a return from any point of the flight stays "
                     f"{clearance:g} m above the terrain model's ground{how}")
    t = float(sp.t[::every][worst])
    fix = " (or RTL_ALT_TYPE 1, terrain-relative, where the vehicle has terrain data)" if param == "RTL_ALT" else how
    return Check("RTL over the ground", FAIL,
                 f"an RTL from t = {t:.1f} s ({sp.phase_at(t)}) at {param} {alt:g} m comes under "
                 f"limits.ground_clearance over the terrain on its way home: it needs {param} >= "
                 f"{float(need.max()):.0f} m{fix}")


def _rtl_over_terrain(sp, every, above, param, alt, clearance, tol) -> Check:
    """ArduCopter's RTL with RTL_ALT_TYPE 1 and a terrain database (ModeRTL::compute_return_target):
    home at RTL_ALT above the vehicle's terrain, or the height above it the vehicle already has."""
    name = "RTL over the ground"
    t = sp.t[::every]
    cruise = np.where(_in_air(sp)[::every], np.maximum(above[::every], alt), np.inf)
    worst = int(np.argmin(cruise))
    words = (f"RTL_ALT_TYPE 1 (terrain-relative) with TERRAIN_ENABLE 1: a return follows the ground at "
             f"{param} {alt:g} m or higher, over the vehicle's terrain database, which fly fills from the model")
    if cruise[worst] >= clearance - tol:
        return Check(name, PASS, f"{words}; it stays {clearance:g} m above the terrain model's ground")
    return Check(name, FAIL, f"{words}: an RTL from t = {t[worst]:.1f} s ({sp.phase_at(float(t[worst]))}) comes "
                             f"{float(cruise[worst]):.1f} m above the ground, under limits.ground_clearance "
                             f"{clearance:g} m: it needs {param} >= {clearance:g} m")


def _terrain_database(info) -> Check:
    """ArduPilot's own terrain database, which fly fills from the model (mavlink/terrain.py)."""
    name = "terrain database"
    if info is None:
        return Check(name, SKIPPED, "needs a vehicle (TERRAIN_ENABLE, TERRAIN_SPACING)")
    enable, spacing = info.capabilities.get("TERRAIN_ENABLE"), info.capabilities.get("TERRAIN_SPACING")
    if enable is None:
        return Check(name, SKIPPED, "the vehicle reports no TERRAIN_ENABLE (built without terrain support): it gets "
                                    "no ground from fly")
    if enable == 0:
        return Check(name, SKIPPED, "TERRAIN_ENABLE 0: the vehicle's terrain features are off (no terrain-relative "
                                    "RTL, no terrain failsafe; a simulator's ground is flat): fly sends it no ground "
                                    "(TERRAIN_ENABLE 1 to have fly fill its terrain database from the model)")
    every = f" every {spacing:g} m (TERRAIN_SPACING)" if spacing else ""
    return Check(name, PASS, f"TERRAIN_ENABLE 1: fly fills the vehicle's terrain database from the model{every}, "
                             "in whole metres, and waits for it to hold the flight's ground before anything is sent")


def _speeds(sp, info) -> Check:
    name = "speeds"
    if info is None:
        return Check(name, SKIPPED, "needs a vehicle (firmware speed limits)")
    if not info.speed_limits:
        return Check(name, SKIPPED, "the vehicle reports no speed limits")
    flown = {"horizontal": float(np.max(np.linalg.norm(sp.velocity[:, :2], axis=1))),
             "ascent": max(0.0, float(np.max(sp.velocity[:, 2]))),
             "descent": max(0.0, float(np.max(-sp.velocity[:, 2])))}
    parts, ok = [], True
    for param, (kind, limit) in info.speed_limits.items():
        within = flown[kind] <= limit * (1 + 1e-3)
        ok &= within
        parts.append(f"{kind} {flown[kind]:.1f} {'<=' if within else '>'} {limit:.1f} m/s ({param})")
    return Check(name, PASS if ok else FAIL, ", ".join(parts))


COM_OBL_RC_ACTIONS = {0: "Position", 1: "Altitude", 2: "Stabilized", 3: "Return", 4: "Land", 5: "Hold",
                      6: "Terminate", 7: "Disarm"}
OFFBOARD_LOSS_TICKS = 3  # setpoint periods PX4 must tolerate: a late tick skipped doubles a gap


def _offboard_loss(flight, info) -> Check:
    """How long a pause in the stream PX4 tolerates (COM_OF_LOSS_T, then COM_OBL_RC_ACT: commander's
    offboard-lost failsafe) beside fly's own link timeout."""
    name = "offboard loss"
    cap = info.capabilities
    loss = cap["COM_OF_LOSS_T"]
    t = flight.setpoints.t
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    action = cap.get("COM_OBL_RC_ACT")
    then = "" if action is None else \
        f", then COM_OBL_RC_ACT {action:g} ({COM_OBL_RC_ACTIONS.get(int(action), 'unknown')})"
    words = (f"PX4 leaves OFFBOARD after COM_OF_LOSS_T {loss:g} s without a setpoint{then}; fly streams one every "
             f"{period:.2f} s and holds after --link-timeout {flight.link_timeout_s:g} s without a heartbeat")
    if loss < OFFBOARD_LOSS_TICKS * period:
        return Check(name, FAIL, f"{words}: a late setpoint or two would trip it (COM_OF_LOSS_T >= "
                                 f"{OFFBOARD_LOSS_TICKS * period:.2f} s, or a higher --rate)")
    return Check(name, PASS, words)


def _in_phase(sp, name: str) -> np.ndarray:
    mask = np.zeros(len(sp.t), bool)
    for phase, a, b in sp.phases:
        mask |= (phase == name) & (sp.t >= a - 1e-9) & (sp.t <= b + 1e-9)
    return mask


def _jerk(sp, within: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) m/s^3: the change of the acceleration over JERK_WINDOW_S (over windows inside the mask
    `within`, if given). The plan's acceleration is constant per stage, and the step between two
    stages, spread by an autopilot's shaper, costs centimetres."""
    if len(sp.t) < 2:
        return np.zeros((0, 3))
    w = max(1, int(round(JERK_WINDOW_S / float(np.median(np.diff(sp.t))))))
    w = min(w, len(sp.t) - 1)
    jerk = (sp.acceleration[w:] - sp.acceleration[:-w]) / (sp.t[w:] - sp.t[:-w])[:, None]
    return jerk if within is None else jerk[within[w:] & within[:-w]]


def _within(check, kind: str, value: float, limit: float, unit: str, param: str, digits: int = 1) -> None:
    ok = value <= limit * (1 + 1e-3)
    check(ok, f"{kind} {value:.{digits}f} {'<=' if ok else '>'} {limit:.{digits}f} {unit} ({param})")


def _capabilities(sp, info, mode: str, params: dict[str, float], drag: float = 0.0, gimbal: str = "auto") -> Check:
    """The flight against what the vehicle says it can do: tilt, its gimbal and the gimbal's ranges,
    for a stream the jerk GUIDED's shaping allows, and for a mission the acceleration AUTO's waypoint
    engine is limited to. (GUIDED limits only its
    corrections to WPNAV_ACCEL, not the plan's own acceleration: AC_PosControl::input_pos_vel_accel_NE
    with limit_output false.) PX4's OFFBOARD hands the setpoints to its position controller as they are
    (MulticopterPositionControl, PositionControl): it bounds the velocity, the tilt (MPC_TILTMAX_AIR) and,
    in the attitude controller, the yaw rate (MC_YAWRATE_MAX), but neither the acceleration nor the jerk;
    its missions are shaped by FlightTaskAuto's limits (_px4_mission)."""
    name = "vehicle limits"
    if info is None:
        return Check(name, SKIPPED, "needs a vehicle (ANGLE_MAX, WPNAV_ACCEL, MNT1_*; PX4: MPC_*, MNT_*)")
    from wyfiwyg_cli.mavlink.state import CAPABILITY_PARAMS

    scale = CAPABILITY_PARAMS.get(info.firmware, {})
    cap = {**info.capabilities, **{k: v * scale[k] for k, v in params.items() if k in scale}}
    if not cap:
        return Check(name, SKIPPED, "the vehicle reports none of its limits")
    accel = float(np.max(np.linalg.norm(sp.acceleration[:, :2], axis=1))) if len(sp.t) else 0.0
    # The tilt holds the drag of the vehicle's own motion too (the profile's drag).
    lean = sp.acceleration[:, :2] + drag * sp.velocity[:, :2]
    tilt = math.atan2(float(np.max(np.linalg.norm(lean, axis=1))), G) if len(sp.t) else 0.0
    deg = math.degrees
    parts, bad = [], []

    def check(ok: bool, text: str) -> None:
        (parts if ok else bad).append(text)

    for param in ("ANGLE_MAX", "MPC_TILTMAX_AIR"):
        if param in cap:
            _within(check, "tilt", deg(tilt), deg(cap[param]), "deg", param)
    if "WPNAV_ACCEL" in cap and mode == "mission":
        _within(check, "acceleration", accel, cap["WPNAV_ACCEL"], "m/s^2", "WPNAV_ACCEL", 2)
    jerk = _jerk(sp)
    if mode == "stream" and len(jerk):
        # GUIDED shapes its desired acceleration to change no faster than these; a plan that asks for
        # more is flown with its corners cut.
        for param, kind, peak in (("PSC_JERK_XY", "horizontal", np.max(np.linalg.norm(jerk[:, :2], axis=1))),
                                  ("PSC_JERK_Z", "vertical", np.max(np.abs(jerk[:, 2])))):
            if param in cap:
                _within(check, f"{kind} jerk", float(peak), cap[param], "m/s^3", param)
    if mode == "stream" and "MC_YAWRATE_MAX" in cap and len(sp.t) > 1:
        _within(check, "yaw rate", deg(float(np.max(np.abs(sp.yaw_rate)))), deg(cap["MC_YAWRATE_MAX"]), "deg/s",
                "MC_YAWRATE_MAX", 0)
    pitch, yaw = sp.gimbal_pitch_rad, sp.gimbal_yaw_rad
    moves = len(pitch) and (np.ptp(pitch) > 1e-3 or np.max(np.abs(pitch)) > 1e-3 or np.max(np.abs(yaw)) > 1e-3)
    if gimbal == "none":
        parts.append("the camera's angles are not flown (--gimbal none)")
    elif cap.get("MNT1_TYPE") == 0:
        check(not moves, "no gimbal (MNT1_TYPE 0)" + (", and the plan moves one" if moves else ""))
    elif "MNT_MODE_IN" in cap:
        _px4_gimbal(sp, cap, mode, bool(moves), check)
    elif len(pitch):
        for axis, values, lo, hi in (("pitch", pitch, "MNT1_PITCH_MIN", "MNT1_PITCH_MAX"),
                                     ("yaw", yaw, "MNT1_YAW_MIN", "MNT1_YAW_MAX")):
            if lo in cap and hi in cap:
                _gimbal_range(check, axis, values, cap[lo], cap[hi], f"{lo}, {hi}")
    if bad:
        vehicle = "px4-sih" if info.firmware == "px4" else "sitl-copter"
        return Check(name, FAIL, "planned for more than the vehicle can do: " + ", ".join(bad)
                     + f" (plan for this vehicle, e.g. --vehicle {vehicle}, or change the parameter)")
    return Check(name, PASS, ", ".join(parts))


def _gimbal_range(check, axis: str, values, lo: float, hi: float, params: str) -> None:
    deg = math.degrees
    a, b = float(np.min(values)), float(np.max(values))
    ok = a >= lo - ANGLE_TOLERANCE and b <= hi + ANGLE_TOLERANCE
    check(ok, f"gimbal {axis} {deg(a):.0f}..{deg(b):.0f} {'within' if ok else 'outside'} {deg(lo):.0f}..{deg(hi):.0f} "
              f"deg ({params})")


def _px4_mission(sp, info, params: dict[str, float], accept: bool) -> Check:
    """The shot (the approach is PX4's own, from take-off at MPC_XY_CRUISE) against the limits that shape
    a PX4 mission's trajectory (FlightTaskAuto::_updateTrajConstraints, _smoothYaw): a plan that asks for
    more is flown later, and wider, than planned: its timing is lost, as --accept-timing accepts."""
    from wyfiwyg_cli.mavlink.state import CAPABILITY_PARAMS

    name = "mission limits"
    scale = CAPABILITY_PARAMS["px4"]
    cap = {**info.capabilities, **{k: v * scale[k] for k, v in params.items() if k in scale}}
    shot = _in_phase(sp, "shot")
    shot = shot if shot.any() else np.ones(len(sp.t), bool)
    deg = math.degrees
    parts, bad = [], []

    def check(ok: bool, text: str) -> None:
        (parts if ok else bad).append(text)

    v, a = sp.velocity[shot], sp.acceleration[shot]
    jerk = _jerk(sp, shot)
    peaks = {"MPC_ACC_HOR": ("horizontal acceleration", float(np.max(np.linalg.norm(a[:, :2], axis=1))), "m/s^2"),
             "MPC_ACC_UP_MAX": ("upward acceleration", max(0.0, float(np.max(a[:, 2]))), "m/s^2"),
             "MPC_ACC_DOWN_MAX": ("downward acceleration", max(0.0, float(np.max(-a[:, 2]))), "m/s^2"),
             "MPC_Z_V_AUTO_UP": ("ascent", max(0.0, float(np.max(v[:, 2]))), "m/s"),
             "MPC_Z_V_AUTO_DN": ("descent", max(0.0, float(np.max(-v[:, 2]))), "m/s")}
    for param, (kind, value, unit) in peaks.items():
        if param in cap:
            _within(check, kind, value, cap[param], unit, param, 2 if unit == "m/s^2" else 1)
    if len(jerk) and "MPC_JERK_AUTO" in cap:  # one limit for each axis's smoothing, x and y synchronised
        for kind, peak in (("horizontal jerk", np.max(np.linalg.norm(jerk[:, :2], axis=1))),
                           ("vertical jerk", np.max(np.abs(jerk[:, 2])))):
            _within(check, kind, float(peak), cap["MPC_JERK_AUTO"], "m/s^3", "MPC_JERK_AUTO")
    if shot.sum() > 2:
        rate = sp.yaw_rate
        for param, kind, value, unit in (
                ("MPC_YAWRAUTO_MAX", "yaw rate", np.max(np.abs(rate[shot])), "deg/s"),
                ("MPC_YAWRAUTO_ACC", "yaw acceleration", np.max(np.abs(np.gradient(rate, sp.t)[shot])), "deg/s^2")):
            if param in cap:
                _within(check, kind, deg(float(value)), deg(cap[param]), unit, param, 0)
    if "MPC_XY_CRUISE" in cap:
        check(True, f"from take-off to the first waypoint at {cap['MPC_XY_CRUISE']:g} m/s (MPC_XY_CRUISE)")
    if "NAV_ACC_RAD" in cap:
        check(True, f"a waypoint counts as reached within {cap['NAV_ACC_RAD']:g} m (NAV_ACC_RAD)")
    if not bad:
        return Check(name, PASS, ", ".join(parts) or "the vehicle reports none of its mission limits")
    detail = "PX4's mission engine is limited to less than the shot asks: " + ", ".join(bad)
    if accept:
        return Check(name, PASS, detail + "; accepted (--accept-timing)")
    return Check(name, FAIL, detail + ": it flies the shot later than planned; fly --mode stream keeps the plan's "
                                      "timing (PX4 bounds a stream by MPC_TILTMAX_AIR), or raise the parameter, or "
                                      "pass --accept-timing")


MNT_MODES_IN = {-1: "disabled", 0: "RC or MAVLink gimbal v2", 1: "RC", 2: "MAVLink ROI", 3: "MAVLink DO_MOUNT",
                4: "MAVLink gimbal v2"}


def _px4_gimbal(sp, cap, mode: str, moves: bool, check) -> None:
    """PX4's gimbal module (src/modules/gimbal): it takes GIMBAL_MANAGER_SET_ATTITUDE and mission gimbal
    items only in MNT_MODE_IN 4 (or 0, where a pilot's RC takes over); with MNT_MODE_OUT 0 (AUX, no gimbal
    device of its own) it clamps the angles to MNT_MIN_PITCH..MNT_MAX_PITCH and +-MNT_RANGE_YAW/2 and
    follows them through a first-order lag of MNT_TAU (OutputBase::_calculate_angle_output)."""
    mode_in = int(cap["MNT_MODE_IN"])
    words = f"MNT_MODE_IN {mode_in} ({MNT_MODES_IN.get(mode_in, 'unknown')})"
    if mode_in not in (0, 4):
        check(not moves, f"{words}: PX4 takes none of fly's gimbal commands, and the plan moves the camera; "
                         "set MNT_MODE_IN 4 (MAVLink gimbal protocol v2; PX4 reads it at boot), or --gimbal none"
              if moves else words)
        return
    check(True, words)
    out = cap.get("MNT_MODE_OUT")
    if out != 0:
        check(True, f"MNT_MODE_OUT {out:g}: the angles go to a gimbal device, within its own range")
        return
    pitch, yaw = sp.gimbal_pitch_rad, sp.gimbal_yaw_rad
    if "MNT_MIN_PITCH" in cap and "MNT_MAX_PITCH" in cap and len(pitch):
        _gimbal_range(check, "pitch", pitch, cap["MNT_MIN_PITCH"], cap["MNT_MAX_PITCH"], "MNT_MIN_PITCH, MNT_MAX_PITCH")
    if "MNT_RANGE_YAW" in cap and len(yaw):
        half = cap["MNT_RANGE_YAW"] / 2
        _gimbal_range(check, "yaw", yaw, -half, half, "MNT_RANGE_YAW")
    if mode == "stream":
        # The stream locks exactly the axes PX4 stabilises and sends the angles MNT_TAU ahead (mavlink/gimbal.py).
        stab, tau = cap.get("MNT_DO_STAB"), cap.get("MNT_TAU")
        if stab is not None:
            how = "locked to the horizon where PX4 stabilises them" if stab else "as a self-levelling gimbal's"
            check(True, f"MNT_DO_STAB {stab:g}: the angles go {how}, the yaw from the nose")
        if tau is not None:
            check(True, f"MNT_TAU {tau:g} s: sent that much ahead")


def _timing(prediction, tolerance_m: float, accept: bool) -> Check:
    """What a mission keeps of the plan's timing as its engine (ArduCopter's, PX4's) is predicted to fly it: the
    duration, and the position at equal time (the mission tolerance, when that is larger)."""
    from wyfiwyg_cli.export.ardupilot_mission import timing_verdict
    from wyfiwyg_cli.export.ardupilot_script import SCRIPT_WORDS

    p = prediction
    if p.onboard:
        return Check("mission timing", PASS, f"the vehicle plays the plan's setpoints on board ({SCRIPT_WORDS}): "
                                             f"{p.duration_s:.1f} s, on the plan's clock")
    ok, detail = timing_verdict(p, tolerance_m)
    if ok:
        return Check("mission timing", PASS, detail)
    if accept:
        return Check("mission timing", PASS, detail + "; accepted (--accept-timing)")
    return Check("mission timing", FAIL, detail + "; fly --mode stream keeps the plan's timing, or pass "
                                                  "--accept-timing")


def _keyframes(plan, accept: bool) -> Check:
    """The plan is what the shot asked: every keyframe within the tolerance the plan was made with (not
    --tolerance-m, which bounds the waypoint engine's flight from the plan)."""
    from wyfiwyg_cli.optimiser.planner import keyframe_tolerance, missed_keyframes

    tol_m, tol_deg = keyframe_tolerance(plan.summary)
    missed = missed_keyframes(plan)
    tolerance = f"the plan's tolerance {tol_m:g} m, {tol_deg:g} deg"
    if not missed:
        return Check("keyframes", PASS, f"all {len(plan.shot.keyframes)} within {tolerance}")
    detail = "; ".join(m.words() for m in missed) + f" ({tolerance})"
    if accept:
        return Check("keyframes", PASS, detail + "; accepted (--accept-missed)")
    return Check("keyframes", FAIL, detail + f": the plan is not the shot asked; `wyfiwyg plan "
                                             f"{plan.shot.file} --fit-timing` plans at a timing that reaches them, "
                                             "or pass --accept-missed to fly it as planned")


def _waypoints(wp) -> Check:
    detail = (f"{len(wp.waypoints)} waypoints, deviation up to {wp.max_deviation_m:.2f} m and "
              f"{wp.max_deviation_deg:.2f} deg (tolerance {wp.tolerance_m:g} m, {wp.tolerance_deg:g} deg)")
    return Check("mission tolerance", PASS if wp.within_tolerance else FAIL, detail)


def _frame(info) -> Check:
    name = "vehicle ready"
    if info is None:
        return Check(name, SKIPPED, "needs a vehicle (EKF origin, home, local position)")
    if info.missing:
        have = info.reported_words()
        return Check(name, FAIL, f"after {info.waited_s:.0f} s the vehicle has not reported "
                                 f"{info.missing_words()}" + (f"; it has reported {have}" if have else "")
                                 + " (wait for its GPS and EKF, or give --ready-timeout more seconds)")
    e, n, u = info.position_enu
    waited = f" after {info.waited_s:.0f} s" if info.waited_s >= 1 else ""
    return Check(name, PASS, f"ready{waited}; placed through its {info.frame.source}; the vehicle is at "
                             f"E {e:.1f}, N {n:.1f}, U {u:.1f} m from the shot origin")


def _arming(arm: bool, info) -> Check:
    if info is None:
        return Check("armed", PASS if arm else SKIPPED, "would arm and take off (--arm)" if arm else "needs a vehicle")
    if info.armed:
        return Check("armed", PASS, "the vehicle is armed")
    if arm:
        return Check("armed", PASS, "disarmed; will arm and take off after confirmation (--arm)")
    return Check("armed", FAIL, "the vehicle is disarmed: pass --arm to arm and take off, or arm it yourself")
