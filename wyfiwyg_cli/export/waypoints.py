"""Waypoints that a waypoint engine can fly within a tolerance of the optimised trajectory.

A waypoint mission cannot carry our timing. The engine model used here is the one every consumer
format shares: after arriving at a waypoint it waits `hold_s`, then flies a straight leg to the next
one at constant speed (so it arrives on time), while heading and gimbal pitch move linearly in time,
the heading the short way round. MAVLink missions differ: a gimbal item (DO_GIMBAL_MANAGER_PITCHYAW,
DO_MOUNT_CONTROL) sets an angle target that the gimbal slews to as soon as the leg starts (ArduPilot
ignores the rates when angles are given), and so does PX4 with a waypoint's yaw (it takes no
CONDITION_YAW); their engines step those angles at the start of each leg, and the deviation just after
the step counts. Waypoints are added greedily at the sample where that flight strays
furthest from the plan (in space-time and in angle, each relative to its tolerance) until the worst
deviation is within tolerance or the cap is reached. The deviations reported are always those of the
final waypoint list, measured at every stage boundary of the trajectory.

A version 2 shot's keep-out objects bound the straight legs too: a leg that comes closer to an object
than its clearance (or than the plan itself comes over that stretch, less the optimiser's 5 cm) is split
at the plan's sample nearest to where it comes closest, however small its deviation.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from wyfiwyg_cli.base.errors import InputError
from wyfiwyg_cli.optimiser.trajectory import Trajectory

# engine -> (heading steps at leg start, gimbal pitch steps at leg start); otherwise linear over the leg.
ENGINES = {"straight": (False, False), "mavlink-ardupilot": (False, True), "mavlink-px4": (True, True)}

# A stretch counts as a hold when the plan is this still for at least HOLD_MIN_S: seeding waypoints at
# both ends lets the engine wait there instead of creeping.
_STILL_SPEED = 0.05  # m/s
_STILL_RATE = 0.2  # deg/s
HOLD_MIN_S = 1.0


@dataclass(frozen=True)
class Waypoint:
    t: float  # s, arrival time on the plan
    position: np.ndarray  # (3,) ENU m
    speed: float  # m/s of the leg arriving here (0 for the first waypoint)
    heading_deg: float  # camera heading, clockwise from north, unwrapped along the mission
    gimbal_pitch_deg: float  # negative down
    hold_s: float = 0.0  # wait here before the next leg


@dataclass(frozen=True)
class WaypointPlan:
    waypoints: list[Waypoint]
    max_deviation_m: float
    max_deviation_deg: float
    within_tolerance: bool
    tolerance_m: float = 1.0
    tolerance_deg: float = 3.0

    @property
    def count(self) -> int:
        return len(self.waypoints)


def _wrap180(deg):
    return (np.asarray(deg, float) + 180.0) % 360.0 - 180.0


def simulate(waypoints: list[Waypoint], t, engine: str = "straight") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The engine's flight at times t: (position (..., 3), heading deg, pitch deg)."""
    tw = np.array([w.t for w in waypoints])
    hold = np.array([w.hold_s for w in waypoints])
    pos = np.array([w.position for w in waypoints], dtype=float)
    head = np.array([w.heading_deg for w in waypoints])
    pitch = np.array([w.gimbal_pitch_deg for w in waypoints])
    return _simulate(tw, hold, pos, head, pitch, np.asarray(t, float), ENGINES[engine])


def _simulate(tw, hold, pos, head, pitch, t, steps=(False, False)):
    j = np.clip(np.searchsorted(tw, t, side="left"), 1, len(tw) - 1)
    i = j - 1
    depart = tw[i] + hold[i]
    span = np.maximum(tw[j] - depart, 1e-12)
    s = np.clip((t - depart) / span, 0.0, 1.0)
    stepped = (s > 0).astype(float)
    p = pos[i] + s[..., None] * (pos[j] - pos[i])
    h = head[i] + (stepped if steps[0] else s) * _wrap180(head[j] - head[i])
    g = pitch[i] + (stepped if steps[1] else s) * (pitch[j] - pitch[i])
    return p, h, g


def _step_jumps(waypoints: list[Waypoint], t, head, pitch, steps) -> float:
    """The largest angle deviation just after a leg starts with a step (between samples, so
    simulate() at the samples misses it): the next waypoint's angle against the plan's at departure."""
    if not any(steps) or len(waypoints) < 2:
        return 0.0
    depart = np.array([w.t + w.hold_s for w in waypoints[:-1]])
    worst = 0.0
    if steps[0]:
        target = np.array([w.heading_deg for w in waypoints[1:]])
        worst = max(worst, float(np.max(np.abs(_wrap180(target - np.interp(depart, t, head))))))
    if steps[1]:
        target = np.array([w.gimbal_pitch_deg for w in waypoints[1:]])
        worst = max(worst, float(np.max(np.abs(target - np.interp(depart, t, pitch)))))
    return worst


def _still_runs(traj: Trajectory, heading: np.ndarray, pitch: np.ndarray) -> list[int]:
    """Sample indices where a hold of at least HOLD_MIN_S starts and ends."""
    t = traj.t
    rate_h = np.abs(np.gradient(heading, t))
    rate_p = np.abs(np.gradient(pitch, t))
    still = (traj.speed < _STILL_SPEED) & (rate_h < _STILL_RATE) & (rate_p < _STILL_RATE)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    seeds = []
    for a, b in zip(edges[0::2], edges[1::2] - 1, strict=True):
        if t[b] - t[a] >= HOLD_MIN_S:
            seeds += [int(a), int(b)]
    return seeds


def choose_waypoints(
    traj: Trajectory,
    tolerance_m: float = 1.0,
    tolerance_deg: float = 3.0,
    max_waypoints: int | None = None,
    engine: str = "straight",
    objects: list = (),
) -> WaypointPlan:
    """The fewest waypoints (greedy) whose engine flight stays within tolerance of `traj`, and whose
    straight legs keep the clearance of the keep-out `objects`."""
    if engine not in ENGINES:
        raise InputError(f"waypoint engine: expected one of {', '.join(ENGINES)}, found {engine!r}")
    steps = ENGINES[engine]
    if not (0 < tolerance_m < math.inf and 0 < tolerance_deg < math.inf):
        raise InputError(f"--tolerance-m and --tolerance-deg: expected finite numbers > 0, found {tolerance_m:g} m "
                         f"and {tolerance_deg:g} deg")
    if max_waypoints is not None and max_waypoints < 2:
        raise InputError(f"--max-waypoints: expected at least 2, found {max_waypoints}")
    t = traj.t
    pos = traj.position
    head = np.degrees(traj.heading_rad)
    pitch = np.degrees(traj.pitch_rad)
    n = len(t)
    zero = np.zeros(n)
    too_close = _clearance_error(pos, list(objects), tolerance_m)

    def leg_error(a: int, b: int) -> np.ndarray:
        sl = slice(a, b + 1)
        idx = np.array([a, b])
        p, h, g = _simulate(t[idx], zero[idx], pos[idx], head[idx], pitch[idx], t[sl], steps)
        dm = np.linalg.norm(p - pos[sl], axis=1) / tolerance_m
        da = np.maximum(np.abs(_wrap180(h - head[sl])), np.abs(g - pitch[sl]))
        if b > a:
            # The step just after departure, charged to the first sample of the leg (a is a waypoint).
            jump = max(abs(float(_wrap180(head[b] - head[a]))) if steps[0] else 0.0,
                       abs(float(pitch[b] - pitch[a])) if steps[1] else 0.0)
            da[1] = max(da[1], jump)
        err = np.maximum(dm, da / tolerance_deg)
        if too_close is not None and b > a + 1:
            k, e = too_close(a, b)
            err[k - a] = max(err[k - a], e)
        return err

    seeds = {0, n - 1, *_still_runs(traj, head, pitch)}
    chosen = sorted(seeds)
    err = np.zeros(n)
    for a, b in zip(chosen[:-1], chosen[1:], strict=True):
        err[a : b + 1] = np.maximum(err[a : b + 1], leg_error(a, b))
    err[chosen] = 0.0
    while max_waypoints is None or len(chosen) < max_waypoints:
        k = int(np.argmax(err))
        if err[k] <= 1.0:
            break
        at = bisect.bisect_left(chosen, k)
        a, b = chosen[at - 1], chosen[at]
        chosen.insert(at, k)
        err[a : k + 1] = leg_error(a, k)
        err[k : b + 1] = leg_error(k, b)
        err[k] = 0.0
    if err.max() <= 1.0:
        _prune(chosen, seeds, leg_error)

    waypoints = _merge_holds(t, pos, head, pitch, chosen, tolerance_m, tolerance_deg)
    p, h, g = simulate(waypoints, t, engine)
    dev_m = float(np.max(np.linalg.norm(p - pos, axis=1)))
    dev_deg = float(max(np.max(np.abs(_wrap180(h - head))), np.max(np.abs(g - pitch)),
                        _step_jumps(waypoints, t, head, pitch, steps)))
    return WaypointPlan(
        waypoints=waypoints,
        max_deviation_m=dev_m,
        max_deviation_deg=dev_deg,
        within_tolerance=dev_m <= tolerance_m * (1 + 1e-9) and dev_deg <= tolerance_deg * (1 + 1e-9),
        tolerance_m=tolerance_m,
        tolerance_deg=tolerance_deg,
    )


def _clearance_error(pos: np.ndarray, objects: list, tolerance_m: float):
    """For the keep-out `objects`: a function of a leg from sample a to sample b (b > a + 1) giving the
    sample to split it at and the error there (above 1 when the leg comes too close, else 0)."""
    if not objects:
        return None
    from wyfiwyg_cli.shotfile.scene import CLEARANCE_TOLERANCE_M, clearances, segment_distance, signed_distance

    own = signed_distance(pos, objects, grown=False)  # (n, K) the plan's distance to each object
    clearance = clearances(objects)

    def error(a: int, b: int) -> tuple[int, float]:
        allowed = np.minimum(clearance, own[a : b + 1].min(axis=0)) - CLEARANCE_TOLERANCE_M
        mid, half = (pos[a] + pos[b]) / 2, np.linalg.norm(pos[b] - pos[a]) / 2
        # The leg lies within `half` of its midpoint: objects farther than that cannot be too close.
        near = np.flatnonzero(signed_distance(mid, objects, grown=False) - half < allowed)
        if not len(near):
            return a + 1, 0.0
        d, frac = segment_distance(pos[a][None], pos[b][None], [objects[j] for j in near], grown=False)
        deficit = allowed[near] - d[0]
        j = int(np.argmax(deficit))
        if deficit[j] <= 0:
            return a + 1, 0.0
        closest = pos[a] + frac[0, j] * (pos[b] - pos[a])
        k = a + 1 + int(np.argmin(np.linalg.norm(pos[a + 1 : b] - closest, axis=1)))
        return k, 1.0 + max(deficit[j], CLEARANCE_TOLERANCE_M) / tolerance_m

    return error


def _prune(chosen: list[int], keep: set[int], leg_error) -> None:
    """Greedy splits are placed one at a time, so some become redundant once their neighbours exist:
    drop every waypoint (but the ends of holds) whose two legs can be flown as one within tolerance."""
    j = 1
    while j < len(chosen) - 1:
        if chosen[j] not in keep and leg_error(chosen[j - 1], chosen[j + 1]).max() <= 1.0:
            del chosen[j]
        else:
            j += 1


def _merge_holds(t, pos, head, pitch, chosen, tolerance_m, tolerance_deg) -> list[Waypoint]:
    """Consecutive waypoints at the same pose become one waypoint that holds (engines hover there)."""
    eps_m = min(0.05, 0.1 * tolerance_m)
    eps_deg = 0.1 * tolerance_deg
    kept: list[list] = []  # [index, hold_s]
    for k in chosen:
        if kept:
            i = kept[-1][0]
            same = (
                np.linalg.norm(pos[k] - pos[i]) < eps_m
                and abs(head[k] - head[i]) < eps_deg
                and abs(pitch[k] - pitch[i]) < eps_deg
            )
            if same:
                kept[-1][1] = float(t[k] - t[i])
                continue
        kept.append([k, 0.0])
    out = []
    for j, (k, hold) in enumerate(kept):
        if j == 0:
            speed = 0.0
        else:
            i, hold_i = kept[j - 1]
            speed = float(np.linalg.norm(pos[k] - pos[i]) / max(t[k] - t[i] - hold_i, 1e-9))
        out.append(Waypoint(float(t[k]), pos[k].copy(), speed, float(head[k]), float(pitch[k]), hold))
    return out


def mission_engine(firmware: str) -> str:
    """The engine model of a MAVLink mission for `firmware` (exports and `fly --mode mission`)."""
    return f"mavlink-{firmware}"
