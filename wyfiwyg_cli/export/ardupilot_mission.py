"""An ArduPilot mission that flies the plan's timing, and the prediction of how it will fly.

A waypoint mission cannot carry time: ArduCopter's AUTO flies each leg with its jerk-limited s-curves
(export/ardupilot_engine.py, a port of AC_WPNav and SCurve) at the leg's DO_CHANGE_SPEED, so what
decides the timing is the engine's limits and the leg speeds. Measured on ArduCopter SITL with the
defaults (WPNAV_JERK 1 m/s^3, WPNAV_ACCEL 2.5 m/s^2), a 61 s orbit took 85 s and a 12.9 s shot 54 s: the
engine never reached the plan's speeds between waypoints a few metres apart. So:

1. `flight_params`: the engine's limits are raised, for the flight only (fly records and restores
   them): WPNAV_JERK to FLIGHT_JERK, WPNAV_ACCEL (and WPNAV_ACCEL_C) to FLIGHT_ACCEL or the plan's
   peak horizontal acceleration with a margin, WPNAV_ACCEL_Z likewise from its vertical one. Never
   lowered; the tilt they need is judged by preflight against ANGLE_MAX.
2. `fit_speeds`: the leg speeds are fitted by flying the engine model: each leg's speed scaled by the
   ratio of the engine's leg time to the plan's, keeping the iterate that stays closest to the plan
   at equal time.
3. `predict`: the engine's flight against the plan at equal shot time (position, camera heading
   with CONDITION_YAW's constant-rate turn starting with each leg, gimbal pitch stepped at leg start
   to the whole degree AP_Mission stores), and the shot's duration: what export and fly report
   before anything flies.
The shot's clock starts at the first waypoint, once the vehicle has settled there (where recording
starts); it waits for the first keyframe's hold, then flies the legs.

The fit (`search`, `fit_speeds`), the prediction and `timing_verdict` serve PX4's missions too: given
an engine with `fly_plan` and a `name` (px4_mission.Px4Engine) instead of WpnavParams.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base import progress
from wyfiwyg_cli.export.waypoints import WaypointPlan, choose_waypoints, mission_engine
from wyfiwyg_cli.mission.ardupilot_engine import WpnavParams, fly

# The engine's limits for the flight. Its legs are s-curves that speed up and slow down around every
# waypoint, so it needs more jerk and acceleration than the plan itself uses to keep the plan's pace:
# on the model, a 61 s orbit at WPNAV_JERK 5 and WPNAV_ACCEL 3 is 4.8 m rms behind the plan at best,
# at 10 and 4 (WPNAV_ACCEL_C 8) 0.8 m rms and 61.1 s.
FLIGHT_JERK = 10.0  # m/s^3 (WPNAV_JERK's range is 1..20)
FLIGHT_ACCEL = 4.0  # m/s^2, at most TILT_SHARE of what ANGLE_MAX allows
FLIGHT_ACCEL_Z = 2.0  # m/s^2
TILT_SHARE = 0.75
G = 9.80665
ACCEL_MARGIN = 1.5  # above the plan's own peaks, where those are higher still
SPEED_FIT_ITERATIONS = 8
# Engine flights the fit may simulate, in mission seconds (each costs about 30 ms per minute of
# mission): a 1 min orbit gets all 2 x 8, a 10 min shot one flight, so that an export stays quick.
SPEED_FIT_BUDGET_S = 1200.0
MIN_SPEED, SPEED_CAP_FACTOR = 0.2, 2.0  # m/s; legs never asked faster than twice the plan's top speed
ENGINE_DT = 0.05  # s between the prediction's samples
# What a mission must keep of the plan, as the engine flies it: the goals the fit aims at and that
# preflight's "mission timing" check holds it to.
GOAL_RMS_M, GOAL_DURATION, GOAL_ANGLE_RMS_DEG = 1.0, 0.05, 3.0
LADDER = (1.0, 2.0, 3.0, 5.0, 8.0)  # multiples of the tolerances whose waypoints are tried
FINALISTS = 2
LADDER_BUDGET_S = 2 * SPEED_FIT_BUDGET_S  # simulated mission seconds the ladder may take at most (a 340 s shot)
MIN_HOLD_S = 0.1  # a hold the fit shortens stays a stop (a hold of 0 would blend into the next leg)


@dataclass(frozen=True)
class Prediction:
    """The engine's flight of the mission against the plan, over the shot (from the first waypoint)."""

    position_rms_m: float
    position_max_m: float
    heading_rms_deg: float
    heading_max_deg: float
    pitch_rms_deg: float
    pitch_max_deg: float
    duration_s: float  # first waypoint to last waypoint, as the engine flies it
    plan_duration_s: float
    onboard: bool = False  # the setpoints played on board (ardupilot_script), not the waypoint engine
    engine: str = "ArduCopter's engine"  # whose mission engine flew it (the verdict names it)

    @property
    def duration_error(self) -> float:
        return self.duration_s / self.plan_duration_s - 1.0 if self.plan_duration_s > 0 else 0.0

    def as_dict(self) -> dict:
        out = {k: v if isinstance(v, (bool, str)) else round(v, 3) for k, v in dataclasses.asdict(self).items()}
        out["duration_error"] = round(self.duration_error, 4)
        return out


@dataclass(frozen=True)
class TunedMission:
    plan: WaypointPlan  # the waypoints with their fitted leg speeds
    engine: object  # what the engine flies with: WpnavParams (the vehicle's and `params`) or a px4_mission.Px4Engine
    params: dict[str, float]  # raw parameters to set for the flight (only raised ones)
    prediction: Prediction
    tolerance_factor: float = 1.0  # the waypoints are those of this multiple of the tolerances
    clearance: object = None  # scene.Approach: the engine's flight's closest to a keep-out object


def _peaks(traj) -> tuple[float, float]:
    """Peak horizontal and vertical acceleration of the plan."""
    acc = traj.acceleration
    if not len(acc):
        return 0.0, 0.0
    return float(np.max(np.linalg.norm(acc[:, :2], axis=1))), float(np.max(np.abs(acc[:, 2])))


def flight_params(traj, vehicle_params: dict[str, float] | None = None,
                  angle_max_rad: float = math.radians(30.0)) -> dict[str, float]:
    """Raw parameters to raise for the flight so that the engine keeps the plan's pace (never lowered;
    the horizontal accelerations within the tilt ANGLE_MAX allows)."""
    have = WpnavParams.from_params(vehicle_params or {})
    accel, accel_z = _peaks(traj)
    tilt_accel = G * math.tan(angle_max_rad)
    # FLIGHT_ACCEL where it leaves the position controller a margin of tilt; more only as the plan needs.
    accel_xy = min(tilt_accel, max(min(FLIGHT_ACCEL, TILT_SHARE * tilt_accel), ACCEL_MARGIN * accel))
    wanted = {  # name: (now, wanted, raw units per SI unit)
        "WPNAV_JERK": (have.jerk, FLIGHT_JERK, 1.0),
        "WPNAV_ACCEL": (have.accel_xy, accel_xy, 100.0),
        "WPNAV_ACCEL_C": (have.corner_accel, min(2.0 * accel_xy, G * math.tan(angle_max_rad) * 0.9), 100.0),
        "WPNAV_ACCEL_Z": (have.accel_z, max(FLIGHT_ACCEL_Z, ACCEL_MARGIN * accel_z), 100.0),
    }
    raw = {name: (now * scale, math.floor(want * scale * 10) / 10) for name, (now, want, scale) in wanted.items()}
    return {name: want for name, (now, want) in raw.items() if want > now + 1e-6}


def _legs(plan: WaypointPlan, speeds, holds) -> list:
    return [(w.position, float(s), float(h)) for w, s, h in zip(plan.waypoints[1:], speeds, holds, strict=True)]


def _first_departure(plan: WaypointPlan) -> float:
    """Plan time of the first leg's start (the mission settles at the first waypoint before t = 0)."""
    w0 = plan.waypoints[0]
    return w0.t + w0.hold_s


def _engine_flight(plan: WaypointPlan, speeds, engine, holds=None):
    """The engine's flight of the waypoints at these leg speeds and holds: ArduCopter's (WpnavParams),
    or another engine's (an object with fly_plan, px4_mission.Px4Engine)."""
    holds = [w.hold_s for w in plan.waypoints[1:]] if holds is None else holds
    if not isinstance(engine, WpnavParams):
        return engine.fly_plan(plan, speeds, holds, ENGINE_DT)
    return fly(plan.waypoints[0].position, _legs(plan, speeds, holds), engine, dt=ENGINE_DT)


def _fitted_holds(flight, plan: WaypointPlan) -> np.ndarray:
    """Each hold of the legs, made to end when the plan's does: a vehicle that arrives late waits
    less, one that arrives early waits longer (never less than MIN_HOLD_S, so it still stops)."""
    wps = plan.waypoints[1:]
    planned = np.array([w.hold_s for w in wps])
    leave = np.array([w.t + w.hold_s for w in wps]) - _first_departure(plan)
    return np.where(planned > 0, np.maximum(leave - flight.arrival, MIN_HOLD_S), 0.0)


def _leg_times(flight, plan: WaypointPlan) -> tuple[np.ndarray, np.ndarray]:
    """(engine leg durations, plan leg durations) of the legs after the first waypoint."""
    wps = plan.waypoints
    engine_depart = np.concatenate([[0.0], flight.hold_end[:-1]])
    plan_depart = np.array([_first_departure(plan)] + [w.t + w.hold_s for w in wps[1:-1]])
    plan_arrive = np.array([w.t for w in wps[1:]])
    return flight.arrival - engine_depart, np.maximum(plan_arrive - plan_depart, 1e-3)


FIT_TASK = "fitting leg speeds to the mission engine"  # what the progress line says


def fit_speeds(plan: WaypointPlan, traj, engine, top_speed: float,
               budget_s: float = SPEED_FIT_BUDGET_S) -> tuple[WaypointPlan, object, Prediction]:
    """The plan's waypoints with the leg speeds whose engine flight stays closest to the plan at equal
    time (rms), the engine's flight and its prediction. Each leg's speed is scaled by how much longer
    than the plan's leg the engine took, from two starts (the plan's leg speeds, and its top speed for
    every leg); a leg's speed also moves its neighbours' corners, so the best iterate is kept, not
    the last. Long missions get fewer tries (`budget_s` of simulated mission)."""
    if len(plan.waypoints) < 2:
        return plan, None, predict(plan, None, traj, _engine_name(engine))
    cap = max(SPEED_CAP_FACTOR * top_speed, MIN_SPEED)
    flights = int(budget_s // max(plan.waypoints[-1].t - plan.waypoints[0].t, 1.0))
    starts = [np.array([w.speed for w in plan.waypoints[1:]]), np.full(len(plan.waypoints) - 1, top_speed)]
    starts = starts[: max(1, min(2, flights // 2))]
    iterations = int(np.clip(flights // len(starts), 1, SPEED_FIT_ITERATIONS))
    best = None
    for k, start in enumerate(starts):
        speeds = np.clip(start, MIN_SPEED, cap)
        holds = np.array([w.hold_s for w in plan.waypoints[1:]])
        for i in range(iterations):
            progress.report(FIT_TASK, k * iterations + i + 1, len(starts) * iterations)
            flight = _engine_flight(plan, speeds, engine, holds)
            guess = predict(plan, flight, traj, _engine_name(engine))
            if best is None or guess.position_rms_m < best[3].position_rms_m:
                best = (speeds.copy(), holds.copy(), flight, guess)
            took, wanted = _leg_times(flight, plan)
            speeds = np.clip(speeds * np.sqrt(took / wanted), MIN_SPEED, cap)
            holds = _fitted_holds(flight, plan)
    progress.report(FIT_TASK, None)
    speeds, holds, flight, prediction = best
    wps = [plan.waypoints[0]] + [dataclasses.replace(w, speed=float(s), hold_s=float(h))
                                 for w, s, h in zip(plan.waypoints[1:], speeds, holds, strict=True)]
    return dataclasses.replace(plan, waypoints=wps), flight, prediction


def _wrap180(deg):
    return (np.asarray(deg, float) + 180.0) % 360.0 - 180.0


def _engine_name(engine) -> str:
    return "ArduCopter's engine" if isinstance(engine, WpnavParams) else engine.name


def predict(plan: WaypointPlan, flight, traj, engine: str = "ArduCopter's engine") -> Prediction:
    """The engine's `flight` of `plan` against the plan's trajectory at equal shot time. A flight with
    its own heading (PX4's: each waypoint's yaw, smoothed) is judged by it; ArduCopter's by the
    CONDITION_YAW each leg starts."""
    wps = plan.waypoints
    t0, t_end = wps[0].t, wps[-1].t
    shift = _first_departure(plan)  # engine time 0 is this plan time
    if flight is None:
        return Prediction(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, t_end - t0, engine=engine)
    t_plan = traj.t[(traj.t >= t0) & (traj.t <= t_end)]
    tau = np.clip(t_plan - shift, 0.0, flight.t[-1])
    pos = np.column_stack([np.interp(tau, flight.t, flight.position[:, k]) for k in range(3)])
    sample = traj.at_time(t_plan)
    dist = np.linalg.norm(pos - sample.position, axis=1)
    # Angles: each leg's items start as the leg does (engine departure); CONDITION_YAW turns at the rate
    # that spans the plan's leg, the gimbal steps to the whole degree AP_Mission keeps.
    depart = np.concatenate([[0.0], flight.hold_end[:-1]])
    leg = np.clip(np.searchsorted(depart, tau, side="right") - 1, 0, len(depart) - 1)
    head = np.array([w.heading_deg for w in wps])
    own_heading = getattr(flight, "heading", None)
    pitch = np.array([w.gimbal_pitch_deg for w in wps])
    if own_heading is not None:  # PX4 keeps the pitch as sent
        heading = np.degrees(np.interp(tau, flight.t, own_heading))
    else:
        pitch = np.trunc(pitch)
        plan_leg = np.maximum(np.array([wps[i + 1].t - wps[i].t - wps[i].hold_s for i in range(len(wps) - 1)]), 1e-3)
        change = _wrap180(head[1:] - head[:-1])
        turned = np.minimum(np.abs(change[leg]), np.abs(change[leg]) / plan_leg[leg] * (tau - depart[leg]))
        heading = head[leg] + np.sign(change[leg]) * turned
    gimbal = np.where(tau > 0, pitch[leg + 1], pitch[0])
    d_head = np.abs(_wrap180(heading - np.degrees(sample.heading_rad)))
    d_pitch = np.abs(gimbal - np.degrees(sample.pitch_rad))
    duration = float(flight.arrival[-1] + shift - t0)

    def rms(x):
        return float(np.sqrt(np.mean(x ** 2))) if len(x) else 0.0

    return Prediction(rms(dist), float(np.max(dist, initial=0.0)), rms(d_head), float(np.max(d_head, initial=0.0)),
                      rms(d_pitch), float(np.max(d_pitch, initial=0.0)), duration, t_end - t0, engine=engine)


def score(p: Prediction) -> float:
    """How far a prediction is from what a mission must keep (1 = at the goals), the worst goal."""
    return max(p.position_rms_m / GOAL_RMS_M, abs(p.duration_error) / GOAL_DURATION,
               p.heading_rms_deg / GOAL_ANGLE_RMS_DEG, p.pitch_rms_deg / GOAL_ANGLE_RMS_DEG)


def _clearance(flight, objects: list):
    """The closest the engine's flight (its s-curves cut the corners of the straight legs) comes to a
    keep-out object, or None."""
    from wyfiwyg_cli.shotfile.scene import closest_approach

    return closest_approach(flight.position, list(objects), legs=False) if flight is not None else None


def tune(traj, tolerance_m: float = 1.0, tolerance_deg: float = 3.0, max_waypoints: int | None = None,
         vehicle_params: dict[str, float] | None = None, raise_limits: bool = True,
         angle_max_rad: float = math.radians(30.0), objects: list = (), widen: bool = True) -> TunedMission:
    """The waypoints, leg speeds and holds whose engine flight comes closest to the plan's goals, the
    parameters to raise (unless `raise_limits` is off: an exported mission flies with the vehicle's
    parameters as they are), and the prediction. The engine slows for every waypoint it passes, so
    with `widen` the waypoints of the tolerances are only where the search starts: coarser ones (LADDER
    times the tolerances) often keep the plan's pace far better, and the one that scores best is kept;
    without it, the tolerances asked are the tolerances kept."""
    params = flight_params(traj, vehicle_params, angle_max_rad) if raise_limits else {}
    engine = WpnavParams.from_params({**(vehicle_params or {}), **params})
    return search(traj, engine, "ardupilot", params, tolerance_m, tolerance_deg, max_waypoints, objects, widen)


def search(traj, engine, firmware: str, params: dict[str, float], tolerance_m: float = 1.0,
           tolerance_deg: float = 3.0, max_waypoints: int | None = None, objects: list = (),
           widen: bool = True) -> TunedMission:
    """The waypoints (of the tolerances, with `widen` also of LADDER multiples of them), leg speeds and
    holds whose flight by `engine` (a mission of `firmware`) scores best, with its prediction."""
    from wyfiwyg_cli.shotfile.scene import clips

    top = float(np.max(np.linalg.norm(traj.velocity[:, :2], axis=1), initial=0.0))
    # A quarter of the budget screens the ladder; then the tolerances' own waypoints get the whole
    # budget (a screening's few flights undersell waypoints that need many speed changes), and the
    # best screened other half of it.
    screened, seen = [], set()
    # A long mission cannot afford the ladder's flights (each a flight of the whole mission): its own
    # waypoints only, as fitted before.
    ladder = LADDER if widen and traj.duration * (len(LADDER) + FINALISTS) <= LADDER_BUDGET_S else (1.0,)
    for factor in ladder:
        plan = choose_waypoints(traj, factor * tolerance_m, factor * tolerance_deg, max_waypoints,
                                mission_engine(firmware), objects)
        key = tuple(w.t for w in plan.waypoints)
        if key in seen:
            continue
        seen.add(key)
        fitted, flight, prediction = fit_speeds(plan, traj, engine, top, SPEED_FIT_BUDGET_S / (4 * len(LADDER)))
        screened.append((factor, plan, fitted, prediction, _clearance(flight, objects)))
    # Missions whose flight keeps the keep-out clearance first, then the tolerances' own, then by score.
    screened.sort(key=lambda c: (clips(c[4]), c[0] != 1.0, score(c[3])))
    best = None
    for factor, plan, fitted, prediction, clearance in screened[:FINALISTS]:
        budget = SPEED_FIT_BUDGET_S if factor == 1.0 else SPEED_FIT_BUDGET_S / 2
        refitted, flight, better = fit_speeds(plan, traj, engine, top, budget)
        near = _clearance(flight, objects)
        if (clips(near), score(better)) < (clips(clearance), score(prediction)):
            fitted, prediction, clearance = refitted, better, near
        if best is None or (clips(clearance), score(prediction)) < (clips(best.clearance), score(best.prediction)):
            best = TunedMission(fitted, engine, params, prediction, factor, clearance)
    return best


def timing_verdict(prediction: Prediction, tolerance_m: float) -> tuple[bool, str]:
    """Whether a mission keeps the plan's timing as its engine (ArduCopter's, PX4's) is predicted to fly it (the
    duration within GOAL_DURATION, and the position at equal time within GOAL_RMS_M rms, or the mission
    tolerance when that is larger), and the figures that say so: `fly`'s preflight and `export` alike."""
    limit = max(GOAL_RMS_M, tolerance_m)
    p = prediction
    ok = abs(p.duration_error) <= GOAL_DURATION and p.position_rms_m <= limit
    return ok, (f"{p.engine} flies the shot in {p.duration_s:.1f} s of {p.plan_duration_s:.1f} s "
                f"({100 * p.duration_error:+.0f}%, limit {100 * GOAL_DURATION:g}%), {p.position_rms_m:.2f} m rms and "
                f"{p.position_max_m:.2f} m at most from the plan at equal time (limit {limit:g} m rms), heading "
                f"{p.heading_rms_deg:.1f} deg rms")
