"""`fly` as a library: build what would be sent (mission items or setpoints), run preflight, and fly
it (upload and verify, or stream) with the safe hold around every step that moves the vehicle."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import enu_to_geodetic
from wyfiwyg_cli.mavlink import preflight
from wyfiwyg_cli.mission.items import FRAME_GLOBAL, MissionItem

MODES = ("mission", "stream")
FIRMWARE_CHOICES = ("auto", "ardupilot", "px4")
MIN_RATE_HZ, MAX_RATE_HZ = 10.0, 50.0
CMD_MISSION_START = 300
# What an ArduPilot mission flies with: no waypoint re-aims the vehicle (the mission's CONDITION_YAW
# items hold the heading across waypoints; with the default 2 each NAV item would face the next one).
ARDUPILOT_MISSION_PARAMS = {"WP_YAW_BEHAVIOR": 0.0}
# GUIDED's velocity controller adds PSC_VELXY_FF times the target velocity to its acceleration: with
# the profile's linear drag (1/s) there, the drag is held at once instead of by the integrator, which
# let the vehicle trail its target by up to 0.8 m at the start and end of every fast leg.
DRAG_FEEDFORWARD_PARAM = "PSC_VELXY_FF"
# A PX4 without RC that loses OFFBOARD falls through COM_OBL_RC_ACT 0 (Position mode) to NAV_RCL_ACT
# (2, Return): on its SITL a stream that stopped went to RTL 1.1 s after its last setpoint
# (COM_OF_LOSS_T 1.0 s), and to HOLD with 5. A stream that dies holds where it is.
PX4_STREAM_PARAMS = {"COM_OBL_RC_ACT": 5.0}
DEFAULT_ANGLE_MAX = math.radians(30.0)  # ArduCopter's ANGLE_MAX, for a vehicle that does not say


@dataclass(frozen=True)
class FlyOptions:
    mode: str = "mission"
    end: str = "hold"
    fence: bool = False
    arm: bool = False
    rate_hz: float = 10.0
    corridor_m: float = 5.0
    link_timeout_s: float = 3.0
    max_home_distance_m: float = 50.0
    tolerance_m: float = 1.0
    tolerance_deg: float = 3.0
    gimbal: str = "auto"
    video: bool = True
    param_record: Path | None = None  # where changed parameters are recorded (None: the default place)
    accept_timing: bool = False  # fly a mission whose predicted timing misses the plan's
    onboard: bool = True  # ArduPilot with scripting: the mission plays the plan's setpoints on board
    accept_missed: bool = False  # fly a plan that misses keyframes beyond its own tolerance

    def check(self) -> None:
        """Exit 2 for options that make no sense, before anything is planned or opened."""
        from wyfiwyg_cli.export.mavlink_items import check_options

        if self.mode not in MODES:
            raise InputError(f"--mode: expected mission or stream, found {self.mode!r}")
        check_options("ardupilot", self.gimbal, self.end)
        if not MIN_RATE_HZ <= self.rate_hz <= MAX_RATE_HZ:
            raise InputError(f"--rate: expected {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz, found {self.rate_hz:g}")
        for option, value in (("--corridor", self.corridor_m), ("--link-timeout", self.link_timeout_s),
                              ("--max-home-distance", self.max_home_distance_m)):
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{option}: expected a positive number, found {value:g}")


@dataclass
class Prepared:
    firmware: str
    setpoints: object  # legs.Setpoints (preflight looks at them in both modes; stream mode sends them)
    checks: list
    waypoint_plan: object = None
    items: list | None = None  # mission mode: exactly what is uploaded (ArduPilot home at seq 0)
    params: dict[str, float] = field(default_factory=dict)  # set for the flight, restored after it
    prediction: object = None  # ArduPilot missions: ardupilot_mission.Prediction of the engine's flight
    route: object = None  # route.Route: the approach over the keep-out objects
    excluded: list = field(default_factory=list)  # --fence: keep-out objects uploaded as exclusion zones
    fence_notes: list[str] = field(default_factory=list)  # --fence: why the others are not
    onboard: object = None  # ardupilot_script.OnboardShot: what ArduPilot's script plays on board

    @property
    def failed(self) -> list:
        return preflight.failures(self.checks)


def drag_feedforward(vehicle) -> dict[str, float]:
    """What GUIDED's controller (a stream's, or a mission's played on board) flies with: the drag fed forward."""
    return {DRAG_FEEDFORWARD_PARAM: round(vehicle.drag, 3)} if vehicle.drag > 0 else {}


def home_item(origin) -> MissionItem:
    """ArduPilot's seq 0: home, AMSL. The vehicle replaces it with its real home."""
    return MissionItem(16, FRAME_GLOBAL, x=origin.lat, y=origin.lon, z=origin.alt)


def approach_vehicle(vehicle, info):
    """The profile with its approach speeds capped by the firmware's own limits, where reported: the
    legs we add must never be what trips a speed check."""
    from wyfiwyg_cli.shotfile.vehicle import with_overrides

    if info is None or not info.speed_limits:
        return vehicle
    fields = {"horizontal": "cruise_speed", "ascent": "max_ascent_speed", "descent": "max_descent_speed"}
    caps: dict[str, float] = {}
    for kind, limit in info.speed_limits.values():
        if limit > 0:
            field = fields[kind]
            caps[field] = min(caps.get(field, getattr(vehicle, field)), limit)
    return with_overrides(vehicle, caps)


def prepare(result, options: FlyOptions, firmware: str, info=None) -> Prepared:
    from wyfiwyg_cli.export.ardupilot_script import scripting_enabled
    from wyfiwyg_cli.mavlink.stream import approach_route, flight_setpoints
    from wyfiwyg_cli.shotfile.scene import keep_out

    shot, traj = result.shot, result.trajectory
    start = info.position_enu if info is not None and info.position_enu is not None else np.zeros(3)
    yaw_now = float(traj.body_heading_rad[0])
    objects = keep_out(shot.scene)
    route = approach_route(start, traj, shot.limits, objects, shot)
    setpoints = flight_setpoints(approach_vehicle(shot.vehicle, info), yaw_now, traj, options.rate_hz, route)
    wp = items = prediction = tuned = clearance = script = onboard = None
    params: dict[str, float] = {}
    if options.mode == "mission":
        from wyfiwyg_cli.export.mavlink_items import mission_items
        from wyfiwyg_cli.export.waypoints import choose_waypoints, mission_engine

        if firmware == "ardupilot" and options.onboard and scripting_enabled(info):
            from wyfiwyg_cli.export.ardupilot_script import onboard_prediction, onboard_shot, script_item, start_plan

            wp, prediction = start_plan(traj), onboard_prediction(traj)
            onboard = onboard_shot(traj, shot.origin, options.rate_hz,
                                   info is not None and info.servo_mount_without_roll, shot.vehicle.drag)
            script = script_item(traj.duration, onboard.tag, len(onboard.setpoints.t))
            params = {**ARDUPILOT_MISSION_PARAMS, **drag_feedforward(shot.vehicle)}
        elif firmware == "ardupilot":
            from wyfiwyg_cli.export.ardupilot_mission import tune

            angle_max = info.capabilities.get("ANGLE_MAX", DEFAULT_ANGLE_MAX) if info is not None else DEFAULT_ANGLE_MAX
            tuned = tune(traj, options.tolerance_m, options.tolerance_deg,
                         vehicle_params=info.engine_params if info is not None else {}, angle_max_rad=angle_max,
                         objects=objects)
            wp, prediction = tuned.plan, tuned.prediction
            params = {**ARDUPILOT_MISSION_PARAMS, **tuned.params}
        else:
            wp = choose_waypoints(traj, options.tolerance_m, options.tolerance_deg, engine=mission_engine(firmware),
                                  objects=objects)
        home = info.home if info is not None and info.home is not None else shot.origin
        items = mission_items(wp, shot.origin, firmware, options.gimbal, options.end, options.video,
                              home_alt=home.alt, route=route, script=script)
        if firmware == "ardupilot":
            items = [home_item(home), *items]
        if objects:
            from wyfiwyg_cli.export.formats import mission_clearance

            path = np.array([w.position for w in wp.waypoints])
            clearance = mission_clearance(path if onboard is None else np.vstack([path, traj.position]), objects,
                                          tuned)
    if options.mode == "stream":
        params = drag_feedforward(shot.vehicle) if firmware == "ardupilot" else dict(PX4_STREAM_PARAMS)
    flight = preflight.FlightPlan(setpoints, options.end, options.mode, options.arm, objects, route, firmware,
                                  clearance, onboard=onboard is not None, gimbal=options.gimbal,
                                  link_timeout_s=options.link_timeout_s)
    checks = preflight.run(shot, flight, info, options.max_home_distance_m, None if onboard else wp, params,
                           prediction, options.accept_timing, options.tolerance_m, result, options.accept_missed)
    prepared = Prepared(firmware, setpoints, checks, wp, items, params, prediction, route, onboard=onboard)
    if options.fence and objects:
        from wyfiwyg_cli.mavlink.fence import exclusions

        paths = _flown_paths(prepared, options, shot, info, start)
        prepared.excluded, prepared.fence_notes = exclusions(objects, paths)
    return prepared


def _flown_paths(prepared: Prepared, options: FlyOptions, shot, info, start) -> list[np.ndarray]:
    """Polylines of everything the vehicle flies: the setpoints (approach and plan), a mission's
    straight legs, and an RTL's way home from the last pose."""
    from wyfiwyg_cli.mavlink.preflight import home_enu

    sp = prepared.setpoints
    paths = [sp.position]
    if prepared.waypoint_plan is not None:
        paths.append(_mission_path(prepared, start))
    if options.end == "rtl":
        paths.append(np.vstack([sp.position[-1], home_enu(shot, info)]))
    return paths


def _load_onboard(link, prepared: Prepared) -> dict:
    """The script and the shot's setpoints onto the vehicle, running."""
    from wyfiwyg_cli.export.ardupilot_script import DATA_NAME, SCRIPT_NAME, check_s, script_text
    from wyfiwyg_cli.mavlink import onboard

    shot = prepared.onboard
    return onboard.load(link, {DATA_NAME: shot.data, SCRIPT_NAME: script_text()}, shot.tag,
                        onboard.READY_TIMEOUT_S + check_s(len(shot.setpoints.t)))


def _mission_path(prepared: Prepared, start) -> np.ndarray:
    """What the mission flies: up, the approach, its waypoints, and the setpoints played on board."""
    from wyfiwyg_cli.mavlink.watch import mission_path

    then = prepared.onboard.setpoints.position if prepared.onboard is not None else ()
    return mission_path(start, prepared.route.cruise, prepared.waypoint_plan.waypoints, prepared.route.via, then)


def _watch(link, prepared: Prepared, options: FlyOptions, info, progress) -> dict:
    """The mission is flying: hold it to its corridor and its link until the shot's last waypoint."""
    from wyfiwyg_cli.mavlink.watch import last_nav_seq, watch_mission

    path = _mission_path(prepared, info.position_enu)
    return watch_mission(link, info.frame, path, last_nav_seq(prepared.items), prepared.setpoints.duration,
                         options.corridor_m, options.link_timeout_s, progress)


def setpoint_rows(sp, origin, every_s: float = 1.0) -> list[dict]:
    """A readable sample of the stream (one row per `every_s`, and the last), frame-independent:
    positions as WGS84 and altitude above the take-off point; velocities NED; angles in degrees."""
    picks = np.unique(np.concatenate([np.searchsorted(sp.t, np.arange(0.0, sp.duration, every_s) - 1e-6),
                                      [len(sp.t) - 1]]))
    lat, lon, _ = enu_to_geodetic(sp.position[picks], origin)
    rows = []
    for j, k in enumerate(picks):
        ve, vn, vu = sp.velocity[k]
        rows.append({
            "t_s": round(float(sp.t[k]), 3), "phase": sp.phase_at(float(sp.t[k])),
            "lat": round(float(lat[j]), 8), "lon": round(float(lon[j]), 8),
            "alt_rel_m": round(float(sp.position[k, 2]), 3),
            "v_north_mps": round(float(vn), 3), "v_east_mps": round(float(ve), 3),
            "v_down_mps": round(-float(vu), 3),
            "yaw_deg": round(math.degrees(float(sp.yaw[k])), 2) % 360.0,
            "gimbal_pitch_deg": round(math.degrees(float(sp.gimbal_pitch_rad[k])), 2),
            "gimbal_yaw_deg": round(math.degrees(float(sp.gimbal_yaw_rad[k])), 2),
        })
    return rows


def execute(link, result, prepared: Prepared, options: FlyOptions, info, progress=None, on_hold=None,
            on_tick=None, on_note=None) -> dict:
    """Send it. Mission: upload, read back, compare (fence too); with --arm, start it. Stream: fly it.
    Any failure once the vehicle may move commands a hold (exit 1). `on_note(text)` hears what it
    waits for (an arm the vehicle refuses for now)."""
    from wyfiwyg_cli.mavlink import mission, params, retry
    from wyfiwyg_cli.mavlink.abort import confirmed, holds_on_failure
    from wyfiwyg_cli.mavlink.fence import upload_fence
    from wyfiwyg_cli.mavlink.modes import set_mode
    from wyfiwyg_cli.mavlink.stream import StreamOptions, fly_stream
    from wyfiwyg_cli.mavlink.watch import in_mission_mode
    from wyfiwyg_cli.shotfile.scene import keep_out

    shot = result.shot
    summary: dict = {}
    if options.fence:
        summary.update(upload_fence(link, shot.limits, shot.origin, excluded=prepared.excluded))
        if prepared.fence_notes:
            summary["fence_skipped"] = prepared.fence_notes
    record = options.param_record or params.default_record_path()
    if options.mode == "mission":
        changed = params.apply(link, prepared.params, record)
        if changed:
            summary["params_set"] = {name: list(v) for name, v in changed.items()}
        if prepared.onboard is not None:
            summary.update(_load_onboard(link, prepared))
        summary["upload_s"] = round(mission.upload_verified(link, prepared.items, mission.MISSION), 3)
        summary["mission_items"] = len(prepared.items)
        summary["verified"] = True
        if not options.arm:
            if params.pending(link, record):
                summary["params_restored"] = f"by the next fly on this vehicle (recorded in {record})"
            return summary
        flown = False
        try:
            with holds_on_failure(link, on_hold):
                if link.firmware == "ardupilot":
                    set_mode(link, "GUIDED")
                    retry.arm(link, on_note)
                    link.require(CMD_MISSION_START, (0, 0), what="MISSION_START")
                else:
                    retry.arm(link, on_note)
                    retry.set_mode(link, "MISSION", on_note)
                summary["started"] = True
                summary.update(_watch(link, prepared, options, info, progress))
                flown = True
        finally:
            # The shot is over, or the vehicle was told to hold: its parameters may change back now,
            # unless it is still flying the mission (a hold that was not confirmed).
            if flown or not in_mission_mode(link):
                restored = params.restore(link, record)
                if restored:
                    summary["params_restored"] = restored
        return summary
    stream_options = StreamOptions(options.rate_hz, options.corridor_m, options.link_timeout_s, options.end,
                                   options.arm, options.gimbal != "none")
    changed = params.apply(link, prepared.params, record) if prepared.params else {}
    if changed:
        summary["params_set"] = {name: list(v) for name, v in changed.items()}
    held: list[str] = []

    def heard(what: str) -> None:
        held.append(what)
        if on_hold is not None:
            on_hold(what)

    try:
        with holds_on_failure(link, heard):
            report = fly_stream(link, result.trajectory, approach_vehicle(shot.vehicle, info), shot.limits, info,
                                stream_options, progress, on_tick, keep_out(shot.scene), shot, on_note)
    finally:
        # The stream has stopped (ended, told to hold, or a pilot took over): the parameters may go back
        # now; not while a vehicle that never confirmed the hold may still be in GUIDED / OFFBOARD (on PX4
        # COM_OBL_RC_ACT is what holds it once the setpoints stop), so the next fly restores them.
        if params.pending(link, record) and not (held and not confirmed(held[-1])):
            summary["params_restored"] = params.restore(link, record)
    summary.update(report.as_dict())
    summary["end_action"] = options.end
    return summary
