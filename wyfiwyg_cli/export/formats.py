"""The export formats: which need an origin and waypoints, their caps, and one entry point.

`export_trajectory` chooses waypoints where the format needs them, with the format's cap, and
renders; it never writes, so the caller can refuse to write a file that misses its tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.base.geo import require_origin
from wyfiwyg_cli.export import litchi
from wyfiwyg_cli.export.heights import REFERENCES, lowest_over_ground
from wyfiwyg_cli.export.waypoints import WaypointPlan, choose_waypoints, mission_engine
from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.shotfile.scene import closest_approach


@dataclass(frozen=True)
class Format:
    name: str
    suffix: str
    geographic: bool
    waypoints: bool  # a waypoint mission (the engine's flight is measured against the plan)
    max_waypoints: int | None = None


FORMATS = {f.name: f for f in (
    Format("qgc-plan", ".plan", True, True),  # QGroundControl
    Format("wpl", ".waypoints", True, True),  # QGC WPL 110: Mission Planner, MAVProxy, mavros
    Format("litchi", ".csv", True, True, max_waypoints=litchi.MAX_WAYPOINTS),
    Format("dji-kmz", ".kmz", True, True),  # DJI WPML: DJI Pilot 2, FlightHub 2
    Format("kml", ".kml", True, False),  # path and camera tour, Google Earth
    Format("csv", ".csv", False, False),  # the sampled trajectory itself
    Format("geojson", ".geojson", True, True),  # path, waypoints, keyframes and fence, for GIS
    Format("ardupilot-onboard", ".zip", True, False),  # mission + Lua script + setpoints: the SD card's files
)}


@dataclass(frozen=True)
class ExportOptions:
    firmware: str = "ardupilot"
    tolerance_m: float = 1.0
    tolerance_deg: float = 3.0
    max_waypoints: int | None = None
    gimbal: str = "auto"
    end: str = "hold"
    video: bool = True
    vehicle_params: dict | None = None  # the firmware's parameters the mission flies with (None: the defaults)
    widen_tolerance: bool = False  # ArduPilot and PX4 missions: also try coarser multiples of the tolerances
    drag: float = 0.0  # 1/s, the vehicle profile's: PX4's engine model flies the airframe with it


@dataclass(frozen=True)
class Export:
    format: Format
    data: bytes | str
    plan: WaypointPlan | None
    mission_items: int | None
    max_waypoints: int | None = None
    limit_problems: tuple[str, ...] = ()  # why the format cannot fly the waypoints as planned
    prediction: object = None  # ardupilot_mission.Prediction: how ArduCopter's AUTO will fly it
    suggested_params: dict | None = None  # what would let it keep the plan's pace (fly sets these itself)
    clearance: object = None  # scene.Approach: the mission's straight legs' closest to a keep-out object
    over_ground: tuple | None = None  # (m, (3,) ENU): the mission's legs' lowest above the terrain model, where

    @property
    def within_tolerance(self) -> bool:
        return (self.plan is None or self.plan.within_tolerance) and not self.limit_problems

    def summary(self) -> dict:
        plan = self.plan
        return {
            "format": self.format.name,
            "heights": REFERENCES[self.format.name],
            "waypoints": plan.count if plan else None,
            "mission_items": self.mission_items,
            "max_deviation_m": plan.max_deviation_m if plan else 0.0,
            "max_deviation_deg": plan.max_deviation_deg if plan else 0.0,
            "tolerance_m": plan.tolerance_m if plan else None,
            "tolerance_deg": plan.tolerance_deg if plan else None,
            "within_tolerance": self.within_tolerance,
            "max_waypoints": self.max_waypoints,
            "limit_problems": list(self.limit_problems),
            **({"min_clearance_m": round(self.clearance.distance, 3), "clearance_object": self.clearance.object.name}
               if self.clearance is not None else {}),
            **({"mission_min_above_ground_m": round(self.over_ground[0], 3),
                "mission_min_above_ground_at_m": [round(float(x), 1) for x in self.over_ground[1]]}
               if self.over_ground is not None else {}),
            **({"predicted": self.prediction.as_dict(), "suggested_params": self.suggested_params}
               if self.prediction is not None else {}),
        }


def _cap(fmt: Format, user_cap: int | None) -> int | None:
    caps = [c for c in (fmt.max_waypoints, user_cap) if c is not None]
    return min(caps) if caps else None


def get_format(name: str) -> Format:
    try:
        return FORMATS[name]
    except KeyError:
        raise InputError(f"--format: expected one of {', '.join(FORMATS)}, found {name!r}") from None


def require_finite(name: str, what: str, t, values: np.ndarray, origin=None) -> None:
    """The one check of every format: no position, angle or speed that is not a number reaches a file
    (JSON would say null, text nan), nor, with an origin, a latitude or longitude. `values` (k, m)
    per time, positions (ENU) in the first three columns."""
    from wyfiwyg_cli.base.geo import enu_to_geodetic

    sets = [(what, values)]
    if origin is not None and np.all(np.isfinite(values[:, :3])):
        with np.errstate(all="ignore"):
            sets.append((f"{what}'s latitude, longitude and altitude",
                         np.column_stack(enu_to_geodetic(values[:, :3], origin))))
    for label, v in sets:
        bad = ~np.all(np.isfinite(v), axis=1)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InputError(f"{name}: the {label} at t = {t[i]:.2f} s is not finite "
                             f"({', '.join(f'{x:g}' for x in v[i])}): nothing written")


def require_finite_trajectory(traj: Trajectory, origin, name: str) -> None:
    require_finite(name, "trajectory", traj.t,
                   np.column_stack([traj.position, traj.velocity, traj.heading_rad, traj.pitch_rad]), origin)


def mission_clearance(path: np.ndarray, objects: list, tuned=None):
    """The closest a mission comes to a keep-out object (scene.Approach, None without objects): its
    straight legs along `path` ((K, 3) ENU vertices), or, where it is closer, the flight ArduCopter's
    engine is predicted to make of it (`tuned`, an ardupilot_mission.TunedMission: its s-curves cut
    the corners)."""
    near = closest_approach(path, list(objects))
    if tuned is not None and tuned.clearance is not None and tuned.clearance.margin < near.margin:
        return tuned.clearance
    return near


def clearance_words(near, engine: bool | str) -> str:
    """Why a mission's flight (scene.Approach of it) is too close to an object; `engine`: as predicted
    for the firmware's mission engine (True: ArduCopter's, or its name)."""
    name = "ArduCopter's waypoint engine" if engine is True else engine
    model = (f"as {name} is predicted to fly it" if engine else
             "flown straight between its waypoints")
    from wyfiwyg_cli.mission.route import object_words

    return (f"the mission ({model}) comes {near.distance:.2f} m from {object_words(near.object)} "
            f"(clearance {near.object.clearance:g} m): a smaller --tolerance-m adds waypoints near it")


def export_trajectory(traj: Trajectory, fmt: Format, origin, name: str, limits=None,
                      options: ExportOptions | None = None, objects: list = (), ground=None) -> Export:
    """Render `traj` in `fmt` (origin may be None only for non-geographic formats; its alt is the
    take-off point's AMSL); a waypoint mission's legs, and a MAVLink mission's take-off, keep clear of
    the keep-out `objects`. `ground` (the Shot: its terrain model and take-off height) gives CSV and
    GeoJSON their heights above the ground, and routes the take-off over it."""
    from wyfiwyg_cli.export import dji_kmz, geojson, kml, mavlink_items, qgc_plan, trajectory_csv, wpl
    from wyfiwyg_cli.shotfile.scene import clips

    opts = options or ExportOptions()
    if fmt.geographic:
        require_origin(origin, f"--format {fmt.name}")
    require_finite_trajectory(traj, origin if fmt.geographic else None, name)
    plan = None
    cap = _cap(fmt, opts.max_waypoints)
    mavlink = fmt.name in ("qgc-plan", "wpl", "ardupilot-onboard")
    prediction = suggested = tuned = script = None
    if fmt.name == "ardupilot-onboard":
        from wyfiwyg_cli.export import ardupilot_script

        if opts.firmware != "ardupilot":
            raise InputError(f"--format {fmt.name} is for ArduPilot (its Lua scripts), not --firmware {opts.firmware}")
        plan, prediction = ardupilot_script.start_plan(traj), ardupilot_script.onboard_prediction(traj)
        from wyfiwyg_cli.mission.mount import SERVO_MOUNT, has_roll_servo

        params = opts.vehicle_params or {}
        onboard = ardupilot_script.onboard_shot(
            traj, origin, servo_without_roll=params.get("MNT1_TYPE") == SERVO_MOUNT and not has_roll_servo(params.get))
        script = ardupilot_script.script_item(traj.duration, onboard.tag, len(onboard.setpoints.t))
    elif mavlink and opts.firmware == "ardupilot":
        from wyfiwyg_cli.export.ardupilot_mission import flight_params, tune

        tuned = tune(traj, opts.tolerance_m, opts.tolerance_deg, cap, opts.vehicle_params, raise_limits=False,
                     objects=objects, widen=opts.widen_tolerance)
        plan, prediction = tuned.plan, tuned.prediction
        suggested = flight_params(traj, opts.vehicle_params)
    elif mavlink and opts.firmware == "px4":
        from wyfiwyg_cli.export import px4_mission

        tuned = px4_mission.tune(traj, opts.tolerance_m, opts.tolerance_deg, cap, opts.vehicle_params, opts.drag,
                                 objects, widen=opts.widen_tolerance)
        plan, prediction = tuned.plan, tuned.prediction
    elif fmt.waypoints:
        engine = mission_engine(opts.firmware) if mavlink else "straight"
        plan = choose_waypoints(traj, opts.tolerance_m, opts.tolerance_deg, cap, engine, objects)
    items = None
    problems = tuple(litchi.limit_problems(plan)) if fmt.name == "litchi" else ()
    if plan is not None:
        require_finite(name, "waypoint", [w.t for w in plan.waypoints],
                       np.array([[*w.position, w.speed, w.heading_deg, w.gimbal_pitch_deg, w.hold_s]
                                 for w in plan.waypoints]), origin if fmt.geographic else None)
    route = None
    if mavlink or (fmt.name == "dji-kmz" and getattr(ground, "terrain", None) is not None):
        # The take-off at the origin (the vehicle's home) climbs over what stands between it and the first
        # waypoint, and over the ground between them (DJI: over the ground only, at its safe take-off
        # height: flyToWaylineMode "safely" climbs to it and crosses there, it has no corners).
        from wyfiwyg_cli.mission.route import route_to

        route = route_to(np.zeros(3), plan.waypoints[0].position, list(objects) if mavlink else [],
                         limits.max_altitude if limits is not None else math.inf,
                         limits.halfplanes() if limits is not None else None, ground)
        if route.blocked:
            problems += (route.blocked,)
    if mavlink:
        items = mavlink_items.mission_items(plan, origin, opts.firmware, opts.gimbal, opts.end, opts.video,
                                            route=route, script=script)
    if fmt.name == "qgc-plan":
        cruise = max((w.speed for w in plan.waypoints), default=0.0)
        data = qgc_plan.qgc_plan(items, origin, opts.firmware, limits, cruise_speed=cruise)
    elif fmt.name == "wpl":
        data = wpl.wpl_text(items, origin)
    elif fmt.name == "ardupilot-onboard":
        data = onboard.zip(wpl.wpl_text(items, origin))
    elif fmt.name == "litchi":
        data = litchi.litchi_csv(plan, origin, opts.video)
    elif fmt.name == "dji-kmz":
        data = dji_kmz.dji_kmz(plan, origin, name, opts.end, opts.video, route.cruise if route is not None else None)
    elif fmt.name == "kml":
        data = kml.kml_document(traj, origin, name)
    elif fmt.name == "geojson":
        data = geojson.geojson_document(traj, plan, origin, name, limits, ground)
    else:
        data = trajectory_csv.trajectory_csv(traj, origin, ground)
    # (The take-off's route keeps its own clearance: route.over, blocked when it cannot.)
    # Played on board, the mission flies the plan itself after its first waypoint.
    path = traj.position if script is not None else np.array([w.position for w in plan.waypoints]) \
        if plan is not None else None
    clearance = mission_clearance(path, objects, tuned) if path is not None else None
    if clips(clearance):
        problems += (clearance_words(clearance, tuned is not None and tuned.prediction.engine),)
    # Over the ground: the mission's legs from the top of the take-off's climb (its crossing, the shot).
    over = lowest_over_ground(np.vstack([route.points[1:-1], path]) if route is not None else path, ground) \
        if path is not None else None
    return Export(fmt, data, plan, len(items) if items is not None else None, cap if fmt.waypoints else None,
                  problems, prediction, suggested, clearance, over)
